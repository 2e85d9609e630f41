"""Accelerometer and gyro give plausible values (at rest before arming: |accel| near g, small rates)."""

import math


def check(c, t_us):
    s = c.bus.sensor
    if s is None:
        return None  # reported by sim_link
    ax, ay, az = s.accel_frd_m_s2
    a = math.sqrt(ax * ax + ay * ay + az * az)
    if not (4.0 < a < 16.0):
        return f"accelerometer implausible: |a| = {a:.1f} m/s^2"
    if any(abs(w) > 1.0 for w in s.gyro_frd_rad_s):
        return "gyro: vehicle moving or gyro faulty"
    return None
