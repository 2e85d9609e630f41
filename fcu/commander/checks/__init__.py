"""Pre-arm checks, one per file. Each `check(c, t_us)` (c: the commander) returns None (pass) or why it fails.

The order here is the order failures are reported; PREARM_CHECK (SYS_STATUS) is set
only while all pass.
"""

from . import baro, battery, calibration, estimator, geofence, gps, imu, mag, mode, sim_link

CHECKS = (calibration, sim_link, imu, mag, baro, estimator, gps, battery, geofence, mode)


def run_all(c, t_us: int) -> list[str]:
    return [r for r in (check.check(c, t_us) for check in CHECKS) if r]
