"""ALTITUDE: monotonic, AMSL, local and relative-to-home altitude."""

from ..dialect import mavlink as m

MSG = "ALTITUDE"
NAN = float("nan")


def build(v):
    bus = v.bus
    e = bus.estimate
    amsl = e.ref_alt_amsl_m - e.pos_ned_m[2]
    rel = amsl - bus.home.alt_amsl_m if bus.home.valid else -e.pos_ned_m[2]
    return m.MAVLink_altitude_message(v.time_us, amsl, amsl, -e.pos_ned_m[2], rel, NAN, NAN)
