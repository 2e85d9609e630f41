"""Pre-arm checks, one per file. Each `check(fw, t_us)` returns None (pass) or the reason it fails.

The order here is the order failures are reported; PREARM_CHECK (SYS_STATUS) is set
only while all pass.
"""

from . import battery, estimator, gps, imu, mag, baro, mode, sim_link

CHECKS = (sim_link, imu, mag, baro, estimator, gps, battery, mode)


def run_all(fw, t_us: int) -> list[str]:
    return [r for r in (c.check(fw, t_us) for c in CHECKS) if r]
