"""AUTO.LAND: descend at MPC_LAND_SPEED over the current (or given) point until the land detector fires."""

from __future__ import annotations

from ..topics import NAN, TrajectorySetpoint
from .base import Mode


class Land(Mode):
    name = "AUTO.LAND"
    needs_local = False  # a vehicle that lost its position must still be able to land
    auto = True
    landing = True
    idles_on_touchdown = True
    disarms_when_landed = True

    def enter(self, t_us: int) -> None:
        e = self.ctx.estimate
        self.xy = (e.pos_ned_m[0], e.pos_ned_m[1]) if e.local_valid else None
        self.yaw = e.yaw_rad
        self.ctx.event(6, "Landing")

    def update(self, t_us: int, dt: float):
        v = self.ctx.params["MPC_LAND_SPEED"]
        local_valid = self.ctx.estimate.local_valid
        if self.xy is None or not local_valid:
            # No horizontal position: level attitude, hold horizontal velocity at zero if known.
            vel_xy = (0.0, 0.0) if local_valid else (NAN, NAN)
            acc_xy = (NAN, NAN) if local_valid else (0.0, 0.0)
            return TrajectorySetpoint(t_us, (NAN, NAN, NAN), (vel_xy[0], vel_xy[1], v),
                                      (acc_xy[0], acc_xy[1], NAN), self.yaw, NAN)
        return TrajectorySetpoint(t_us, (self.xy[0], self.xy[1], NAN), (0.0, 0.0, v), (NAN, NAN, NAN),
                                  self.yaw, NAN)
