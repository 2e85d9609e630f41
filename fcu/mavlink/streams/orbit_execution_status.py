"""ORBIT_EXECUTION_STATUS: the orbit being flown (QGC draws it), sent only while the orbit mode publishes one."""

from ..dialect import mavlink as m
from . import builder

MSG = "ORBIT_EXECUTION_STATUS"
STALE_US = 100_000  # the orbit mode publishes every navigator tick (20 ms); older means it is not flying


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    o = v.bus.orbit_status
    if o.time_us < 0 or v.time_us - o.time_us > STALE_US:
        return None
    return (o.time_us, o.radius_m, m.MAV_FRAME_GLOBAL,
            int(round(o.lat_deg * 1e7)), int(round(o.lon_deg * 1e7)),
            o.alt_amsl_m)


CLASS = m.MAVLink_orbit_execution_status_message
build = builder(fields, CLASS)
