"""GPS quality meets EKF2_REQ_* (only for modes that need a global position, or if arming needs one)."""


def check(c, t_us):
    mode = c.mode
    p = c.params
    if not (mode.needs_global or mode.needs_home or not p["COM_ARM_WO_GPS"]):
        return None
    g = c.bus.gps
    if g is None or t_us - g.time_us > 1_000_000:
        return "GPS: no data"
    if g.fix_type < 3:
        return f"GPS: no 3D fix (fix type {g.fix_type})"
    if g.satellites < p["EKF2_REQ_NSATS"]:
        return f"GPS: {g.satellites} satellites, {p['EKF2_REQ_NSATS']} required"
    if g.eph_m > p["EKF2_REQ_EPH"]:
        return f"GPS: horizontal accuracy {g.eph_m:.1f} m > {p['EKF2_REQ_EPH']:.1f} m"
    if not c.bus.home.valid:
        return "home position not set"
    return None
