"""The estimator reports attitude (and, where the mode needs them, position) healthy."""


def check(c, t_us):
    st = c.bus.estimator_status
    if st is None:
        return "estimator: starting"
    if not st.attitude_ok or not st.converged:
        return st.reason or "estimator: not converged"
    mode = c.mode
    needs_pos = mode.needs_local or mode.needs_global or not c.params["COM_ARM_WO_GPS"]
    if needs_pos and not st.local_position_ok:
        return st.reason or "estimator: no local position"
    if c.params["COM_FAST_START"] == 0 and t_us < c.params["COM_START_T"] * 1e6:
        return "system still starting"
    return None
