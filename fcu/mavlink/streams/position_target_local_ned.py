"""POSITION_TARGET_LOCAL_NED: the trajectory setpoint the position controller follows (NaN = not controlled)."""

from ..dialect import mavlink as m
from . import builder

MSG = "POSITION_TARGET_LOCAL_NED"
_BITS = (1, 2, 4, 8, 16, 32, 64, 128, 256)


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    sp = v.bus.trajectory_setpoint
    vals = sp.pos_ned_m + sp.vel_ned_m_s + sp.acc_ned_m_s2
    mask = 0
    out = []
    for bit, x in zip(_BITS, vals):
        if x != x:
            mask |= bit
            out.append(0.0)
        else:
            out.append(x)
    yaw, yr = sp.yaw_rad, sp.yawspeed_rad_s
    if yaw != yaw:
        mask |= 1024
        yaw = 0.0
    if yr != yr:
        mask |= 2048
        yr = 0.0
    return (v.time_boot_ms(), m.MAV_FRAME_LOCAL_NED, mask, *out, yaw, yr)


CLASS = m.MAVLink_position_target_local_ned_message
build = builder(fields, CLASS)
