"""ATTITUDE_TARGET: the attitude (or body-rate) setpoint and collective thrust the controllers follow."""

from ...topics import RatesSetpoint
from ..dialect import mavlink as m
from . import builder

MSG = "ATTITUDE_TARGET"
_IDLE_Q = (1.0, 0.0, 0.0, 0.0)


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    bus = v.bus
    sp = bus.attitude_setpoint
    if sp is None:
        return (v.time_boot_ms(), 0, _IDLE_Q, 0.0, 0.0, 0.0, 0.0)
    thrust = -sp.thrust_body[2]
    if isinstance(sp, RatesSetpoint):
        p, q, r = sp.rates_frd_rad_s
        return (v.time_boot_ms(), 128, _IDLE_Q, p, q, r, thrust)
    p, q, r = bus.rates_setpoint.rates_frd_rad_s if bus.rates_setpoint is not None else (0.0, 0.0, 0.0)
    return (v.time_boot_ms(), 0, sp.q_d_wxyz, p, q, r, thrust)


CLASS = m.MAVLink_attitude_target_message
build = builder(fields, CLASS)
