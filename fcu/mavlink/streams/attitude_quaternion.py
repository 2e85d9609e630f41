"""ATTITUDE_QUATERNION: attitude quaternion (w, x, y, z) body FRD -> NED, body rates."""

from ..dialect import mavlink as m
from . import builder

MSG = "ATTITUDE_QUATERNION"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    e = v.bus.estimate
    w, x, y, z = e.q_wxyz
    p, q, r = e.rates_frd_rad_s
    return (v.time_boot_ms(), w, x, y, z, p, q, r, [0.0, 0.0, 0.0, 0.0])


CLASS = m.MAVLink_attitude_quaternion_message
build = builder(fields, CLASS)
