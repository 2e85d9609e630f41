"""ALTITUDE: monotonic, AMSL, local and relative-to-home altitude."""

from ..dialect import mavlink as m

MSG = "ALTITUDE"
NAN = float("nan")


def build(v):
    fw = v.fw
    e = fw.estimate
    amsl = fw.ref_alt_amsl_m() - e.pos_ned_m[2]
    rel = amsl - fw.home.alt_amsl_m if fw.home.valid else -e.pos_ned_m[2]
    return m.MAVLink_altitude_message(fw.time_us, amsl, amsl, -e.pos_ned_m[2], rel, NAN, NAN)
