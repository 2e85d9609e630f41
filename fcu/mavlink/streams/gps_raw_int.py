"""GPS_RAW_INT: the raw GPS solution as received (MAVSDK's gps_info / raw_gps)."""

import math

from ..dialect import mavlink as m
from . import builder

MSG = "GPS_RAW_INT"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    g = v.bus.gps
    if g is None:
        return (v.time_us, m.GPS_FIX_TYPE_NO_GPS, 0, 0, 0, 65535, 65535,
                65535, 65535, 0)
    vn, ve, _ = g.vel_ned_m_s
    speed = math.hypot(vn, ve)
    cog = int(round(math.degrees(math.atan2(ve, vn)) * 100)) % 36000 if speed > 0.05 else 65535
    return (
        g.time_us, g.fix_type, int(round(g.lat_deg * 1e7)), int(round(g.lon_deg * 1e7)),
        int(round(g.alt_amsl_m * 1000)), _u16(g.eph_m * 100), _u16(g.epv_m * 100), _u16(speed * 100), cog,
        g.satellites, 0, int(g.eph_m * 1000), int(g.epv_m * 1000), 0, 0, 0)


def _u16(x: float) -> int:
    return max(0, min(65534, int(round(x))))


CLASS = m.MAVLink_gps_raw_int_message
build = builder(fields, CLASS)
