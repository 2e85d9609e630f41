"""MANUAL and STABILIZED: sticks command attitude (tilt up to MPC_MAN_TILT_MAX) and collective thrust.

For a multicopter PX4 flies both the same way (self-levelling). Throttle 0..1 maps
to thrust with the hover thrust at mid stick (PX4's MPC_THR_CURVE = 0): 0 -> MPC_THR_MIN,
0.5 -> MPC_THR_HOVER, 1 -> MPC_THR_MAX. Yaw stick = yaw rate (MPC_MAN_Y_MAX).
"""

from __future__ import annotations

import math

from ..control.attitude import euler_to_quat
from ..topics import AttitudeSetpoint
from .posctl import _Manual, _deadband


class Stabilized(_Manual):
    name = "STABILIZED"
    position_controlled = False

    def update(self, t_us: int, dt: float):
        p = self.ctx.params
        mc = self.ctx.manual
        tilt = math.radians(p["MPC_MAN_TILT_MAX"])
        roll = _deadband(mc.y) * tilt
        pitch = -_deadband(mc.x) * tilt
        yaw, yawrate = self._yaw(mc.r, dt)
        hover = p["MPC_THR_HOVER"]
        z = min(1.0, max(0.0, mc.z))
        if z < 0.5:
            thrust = p["MPC_THR_MIN"] + (hover - p["MPC_THR_MIN"]) * (z / 0.5)
        else:
            thrust = hover + (p["MPC_THR_MAX"] - hover) * ((z - 0.5) / 0.5)
        return AttitudeSetpoint(t_us, euler_to_quat(roll, pitch, yaw), (0.0, 0.0, -thrust), yawrate)


class Manual(Stabilized):
    name = "MANUAL"
