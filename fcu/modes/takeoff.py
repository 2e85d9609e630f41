"""AUTO.TAKEOFF: climb vertically to the takeoff altitude, then switch to Hold (as PX4 does).

The altitude is MAV_CMD_NAV_TAKEOFF's param7 (AMSL), at least MIS_TAKEOFF_ALT above home (a lower
one is raised: "Using minimum takeoff altitude"), without one MIS_TAKEOFF_ALT above home; a
vehicle already higher stays where it is ("Already higher than takeoff altitude").
"""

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
        min_alt = home_alt + p["MIS_TAKEOFF_ALT"]
        if alt is None:
            alt = min_alt
        elif alt < min_alt:  # PX4: a commanded altitude below home + MIS_TAKEOFF_ALT is raised to it
            if alt < min_alt - 0.1:
                ctx.event(2, f"Using minimum takeoff altitude: {p['MIS_TAKEOFF_ALT']:.2f} m")
            alt = min_alt
        self.target_alt_amsl_m = None
        z = ctx.ref_alt_amsl_m() - alt
        if z > e.pos_ned_m[2] + 0.1 and not ctx.landed:
            ctx.event(2, "Already higher than takeoff altitude")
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
