"""ATTITUDE: Euler angles and body rates of the estimate."""

from ..dialect import mavlink as m

MSG = "ATTITUDE"


def build(v):
    e = v.bus.estimate
    p, q, r = e.rates_frd_rad_s
    return m.MAVLink_attitude_message(v.time_boot_ms(), e.roll_rad, e.pitch_rad, e.yaw_rad, p, q, r)
