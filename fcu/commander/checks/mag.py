"""Magnetometer present and updating with a plausible field strength."""

import math

STALE_US = 500_000


def check(c, t_us):
    t_mag = c.bus.sensor_times.mag_us
    if t_mag < 0 or t_us - t_mag > STALE_US:
        return "magnetometer: no data"
    mx, my, mz = c.bus.sensor.mag_frd_gauss
    b = math.sqrt(mx * mx + my * my + mz * mz)
    if not (0.1 < b < 1.5):
        return f"magnetometer: field {b:.2f} gauss implausible"
    return None
