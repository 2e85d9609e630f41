"""AUTO.LOITER (PX4 "Hold"): stop, hold position and heading; DO_REPOSITION flies to a new point."""

from __future__ import annotations

from ..topics import NAN, TrajectorySetpoint
from .base import Approach, Mode


class Hold(Mode):
    name = "AUTO.LOITER"
    needs_local = True
    can_arm = True
    auto = True
    repositions = True

    def enter(self, t_us: int) -> None:
        e = self.ctx.estimate
        self.yaw = e.yaw_rad
        self.approach = None
        # Brake: hold where a constant deceleration would stop us, not where we are now.
        a = max(0.5, self.ctx.params["MPC_ACC_HOR"])
        vn, ve, _ = e.vel_ned_m_s
        self.target = (e.pos_ned_m[0] + vn * abs(vn) / (2 * a), e.pos_ned_m[1] + ve * abs(ve) / (2 * a),
                       e.pos_ned_m[2])
        if abs(vn) + abs(ve) > 0.5:
            self._go(self.target, None)

    def reposition(self, target_ned, yaw_rad: float | None, speed_m_s: float | None = None) -> None:
        """Fly to `target_ned` and hold there (PX4 handles DO_REPOSITION in Hold)."""
        self._go(target_ned, yaw_rad, speed_m_s)

    def _go(self, target, yaw, speed=None) -> None:
        p = self.ctx.params
        self.target = tuple(target)
        if yaw is not None:
            self.yaw = yaw
        self.approach = Approach(self.ctx.estimate.pos_ned_m, target, speed or self.ctx.cruise.get(),
                                 p["MPC_Z_V_AUTO_UP"], p["MPC_Z_V_AUTO_DN"], p["MPC_ACC_HOR"])

    def update(self, t_us: int, dt: float):
        if self.approach is not None:
            pos, vel, acc = self.approach.update(dt)
            return TrajectorySetpoint(t_us, pos, vel, acc, self.yaw, NAN)
        return TrajectorySetpoint(t_us, self.target, (0.0, 0.0, 0.0), (NAN, NAN, NAN), self.yaw, NAN)
