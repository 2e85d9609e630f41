"""LOCAL_POSITION_NED: estimated local position and velocity."""

from ..dialect import mavlink as m
from . import builder

MSG = "LOCAL_POSITION_NED"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    e = v.bus.estimate
    if not e.local_valid:
        return None
    x, y, z = e.pos_ned_m
    vx, vy, vz = e.vel_ned_m_s
    return (v.time_boot_ms(), x, y, z, vx, vy, vz)


CLASS = m.MAVLink_local_position_ned_message
build = builder(fields, CLASS)
