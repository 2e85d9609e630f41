"""AUTO.RTL (PX4 "Return"): climb to RTL_RETURN_ALT, fly home at cruise speed, land there."""

from __future__ import annotations

from ..topics import NAN, TrajectorySetpoint
from .base import Approach, Mode


class Rtl(Mode):
    name = "AUTO.RTL"
    needs_local = True
    needs_global = True
    needs_home = True
    auto = True
    idles_on_touchdown = True
    disarms_when_landed = True

    def enter(self, t_us: int) -> None:
        ctx = self.ctx
        e = ctx.estimate
        home = ctx.home.pos_ned_m
        self.yaw = e.yaw_rad
        return_z = home[2] - ctx.params["RTL_RETURN_ALT"]
        self.return_z = min(return_z, e.pos_ned_m[2])  # never descend before flying home
        self.phase = "climb"
        self._start_leg((e.pos_ned_m[0], e.pos_ned_m[1], self.return_z))
        ctx.event(6, "RTL: returning to home")

    def _start_leg(self, target) -> None:
        p = self.ctx.params
        self.approach = Approach(self.ctx.estimate.pos_ned_m, target, self.ctx.cruise.get(),
                                 p["MPC_Z_V_AUTO_UP"], p["MPC_Z_V_AUTO_DN"], p["MPC_ACC_HOR"])

    def update(self, t_us: int, dt: float):
        ctx = self.ctx
        pos, vel, acc = self.approach.update(dt)
        if self.approach.done:
            if self.phase == "climb":
                self.phase = "return"
                home = ctx.home.pos_ned_m
                self._start_leg((home[0], home[1], self.return_z))
            elif self.phase == "return":
                self.phase = "land"
                self.xy = (ctx.home.pos_ned_m[0], ctx.home.pos_ned_m[1])
        if self.phase == "land":
            v = ctx.params["MPC_LAND_SPEED"]
            return TrajectorySetpoint(t_us, (self.xy[0], self.xy[1], NAN), (0.0, 0.0, v), (NAN, NAN, NAN),
                                      self.yaw, NAN)
        return TrajectorySetpoint(t_us, pos, vel, acc, self.yaw, NAN)

    @property
    def landing(self) -> bool:  # type: ignore[override]
        return self.phase == "land"
