"""ATTITUDE_QUATERNION: attitude quaternion (w, x, y, z) body FRD -> NED, body rates."""

from ..dialect import mavlink as m

MSG = "ATTITUDE_QUATERNION"


def build(v):
    e = v.bus.estimate
    w, x, y, z = e.q_wxyz
    p, q, r = e.rates_frd_rad_s
    return m.MAVLink_attitude_quaternion_message(v.time_boot_ms(), w, x, y, z, p, q, r, [0.0, 0.0, 0.0, 0.0])
