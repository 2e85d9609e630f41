"""Magnetometer present and updating with a plausible field strength."""

import math

STALE_US = 500_000


def check(fw, t_us):
    if fw.last_mag_us < 0 or t_us - fw.last_mag_us > STALE_US:
        return "magnetometer: no data"
    mx, my, mz = fw.sensor.mag_frd_gauss
    b = math.sqrt(mx * mx + my * my + mz * mz)
    if not (0.1 < b < 1.5):
        return f"magnetometer: field {b:.2f} gauss implausible"
    return None
