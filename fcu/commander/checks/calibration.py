"""No sensor calibration in progress (PX4: calibration_enabled in vehicle_status refuses arming)."""


def check(c, t_us):
    return "system is calibrating" if c.calibrating else None
