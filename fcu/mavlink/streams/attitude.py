"""ATTITUDE: Euler angles and body rates of the estimate."""

from ..dialect import mavlink as m
from . import builder

MSG = "ATTITUDE"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    e = v.bus.estimate
    p, q, r = e.rates_frd_rad_s
    return (v.time_boot_ms(), e.roll_rad, e.pitch_rad, e.yaw_rad, p, q, r)


CLASS = m.MAVLink_attitude_message
build = builder(fields, CLASS)
