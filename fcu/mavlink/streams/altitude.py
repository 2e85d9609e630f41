"""ALTITUDE: monotonic, AMSL, local and relative-to-home altitude."""

from ..dialect import mavlink as m
from . import builder

MSG = "ALTITUDE"
NAN = float("nan")


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    bus = v.bus
    e = bus.estimate
    amsl = e.ref_alt_amsl_m - e.pos_ned_m[2]
    rel = amsl - bus.home.alt_amsl_m if bus.home.valid else -e.pos_ned_m[2]
    return (v.time_us, amsl, amsl, -e.pos_ned_m[2], rel, NAN, NAN)


CLASS = m.MAVLink_altitude_message
build = builder(fields, CLASS)
