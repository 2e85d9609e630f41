"""HOME_POSITION: where RTL returns to (MAVSDK's home and is_home_position_ok)."""

from ..dialect import mavlink as m

MSG = "HOME_POSITION"


def build(v):
    h = v.bus.home
    if not h.valid:
        return None
    x, y, z = h.pos_ned_m
    return m.MAVLink_home_position_message(int(round(h.lat_deg * 1e7)), int(round(h.lon_deg * 1e7)),
                                           int(round(h.alt_amsl_m * 1000)), x, y, z, [1.0, 0.0, 0.0, 0.0],
                                           0.0, 0.0, 0.0, v.time_us)
