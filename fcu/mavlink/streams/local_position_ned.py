"""LOCAL_POSITION_NED: estimated local position and velocity."""

from ..dialect import mavlink as m

MSG = "LOCAL_POSITION_NED"


def build(v):
    e = v.bus.estimate
    if not e.local_valid:
        return None
    x, y, z = e.pos_ned_m
    vx, vy, vz = e.vel_ned_m_s
    return m.MAVLink_local_position_ned_message(v.time_boot_ms(), x, y, z, vx, vy, vz)
