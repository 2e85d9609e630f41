"""AUTO.TAKEOFF: climb vertically to the takeoff altitude, then switch to Hold (as PX4 does)."""

from __future__ import annotations

from ..topics import NAN, TrajectorySetpoint
from .base import Approach, Mode


class Takeoff(Mode):
    name = "AUTO.TAKEOFF"
    needs_local = True
    needs_home = True
    needs_armed = True
    can_arm = True
    auto = True
    taking_off = True
    then = "AUTO.LOITER"
    completed_text = "Takeoff complete, holding"
    ACCEPT_M = 0.3

    def __init__(self, ctx):
        super().__init__(ctx)
        self.target_alt_amsl_m = None  # from MAV_CMD_NAV_TAKEOFF param7, else MIS_TAKEOFF_ALT above home

    def enter(self, t_us: int) -> None:
        ctx = self.ctx
        e = ctx.estimate
        p = ctx.params
        home_alt = ctx.home.alt_amsl_m
        alt = self.target_alt_amsl_m
        if alt is None:
            alt = home_alt + p["MIS_TAKEOFF_ALT"]
        self.target_alt_amsl_m = None
        z = ctx.ref_alt_amsl_m() - alt
        self.yaw = e.yaw_rad
        self.target = (e.pos_ned_m[0], e.pos_ned_m[1], min(z, e.pos_ned_m[2]))
        start = (e.pos_ned_m[0], e.pos_ned_m[1], e.pos_ned_m[2])
        self.approach = Approach(start, self.target, 1.0, p["MPC_TKO_SPEED"], p["MPC_Z_V_AUTO_DN"], 2.0)
        ctx.event(6, f"Takeoff to {alt - home_alt:.1f} m above home")

    def update(self, t_us: int, dt: float):
        pos, vel, acc = self.approach.update(dt)
        e = self.ctx.estimate
        if self.approach.done and abs(e.pos_ned_m[2] - self.target[2]) < self.ACCEPT_M:
            self.completed = True
        return TrajectorySetpoint(t_us, pos, vel, acc, self.yaw, NAN)
