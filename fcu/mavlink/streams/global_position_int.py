"""GLOBAL_POSITION_INT: estimated global position (degE7, mm), height above home, velocity, heading."""

import math

from ..dialect import mavlink as m
from . import builder

MSG = "GLOBAL_POSITION_INT"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    bus = v.bus
    e = bus.estimate
    if not e.global_valid:
        return None
    lat, lon, alt = v.frame.to_global(e, e.pos_ned_m)
    rel = alt - bus.home.alt_amsl_m if bus.home.valid else 0.0
    vx, vy, vz = e.vel_ned_m_s
    hdg = int(round(math.degrees(e.yaw_rad) * 100)) % 36000
    return (
        v.time_boot_ms(), int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1000)),
        int(round(rel * 1000)), _i16(vx * 100), _i16(vy * 100), _i16(vz * 100), hdg)


def _i16(x: float) -> int:
    return max(-32767, min(32767, int(round(x))))


CLASS = m.MAVLink_global_position_int_message
build = builder(fields, CLASS)
