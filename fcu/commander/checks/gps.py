"""GPS quality meets EKF2_REQ_* (only for modes that need a global position, or if arming needs one)."""


def check(fw, t_us):
    mode = fw.commander.mode
    if not (mode.needs_global or mode.needs_home or not fw.params["COM_ARM_WO_GPS"]):
        return None
    g = fw.gps
    if g is None or t_us - g.time_us > 1_000_000:
        return "GPS: no data"
    if g.fix_type < 3:
        return f"GPS: no 3D fix (fix type {g.fix_type})"
    if g.satellites < fw.params["EKF2_REQ_NSATS"]:
        return f"GPS: {g.satellites} satellites, {fw.params['EKF2_REQ_NSATS']} required"
    if g.eph_m > fw.params["EKF2_REQ_EPH"]:
        return f"GPS: horizontal accuracy {g.eph_m:.1f} m > {fw.params['EKF2_REQ_EPH']:.1f} m"
    if not fw.home.valid:
        return "home position not set"
    return None
