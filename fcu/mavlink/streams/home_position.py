"""HOME_POSITION: where RTL returns to (MAVSDK's home and is_home_position_ok)."""

from ..dialect import mavlink as m
from . import builder

MSG = "HOME_POSITION"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    h = v.bus.home
    if not h.valid:
        return None
    x, y, z = h.pos_ned_m
    return (int(round(h.lat_deg * 1e7)), int(round(h.lon_deg * 1e7)),
            int(round(h.alt_amsl_m * 1000)), x, y, z, [1.0, 0.0, 0.0, 0.0],
            0.0, 0.0, 0.0, v.time_us)


CLASS = m.MAVLink_home_position_message
build = builder(fields, CLASS)
