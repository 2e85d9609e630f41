"""VFR_HUD: ground speed, heading, throttle, altitude, climb rate."""

import math

from ..dialect import mavlink as m
from . import builder

MSG = "VFR_HUD"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    bus = v.bus
    e = bus.estimate
    vn, ve, vd = e.vel_ned_m_s
    speed = math.hypot(vn, ve)
    alt = e.ref_alt_amsl_m - e.pos_ned_m[2]
    heading = int(round(math.degrees(e.yaw_rad))) % 360
    return (speed, speed, heading, int(round(100 * bus.torque_setpoint.thrust_norm)), alt,
            -vd)


CLASS = m.MAVLink_vfr_hud_message
build = builder(fields, CLASS)
