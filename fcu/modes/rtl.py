"""AUTO.RTL (PX4 "Return"): climb to RTL_RETURN_ALT above the destination (home, the nearest rally point
or the mission's landing, per RTL_TYPE), fly there at cruise speed on the direct path, land there."""

from __future__ import annotations

from ..mission import store as ms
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
        name, self.destination = self._destination()
        self.yaw = e.yaw_rad
        return_z = self.destination[2] - ctx.params["RTL_RETURN_ALT"]
        self.return_z = min(return_z, e.pos_ned_m[2])  # never descend before flying home
        self.phase = "climb"
        self._start_leg((e.pos_ned_m[0], e.pos_ned_m[1], self.return_z))
        ctx.event(6, f"RTL: returning to {name}")

    def _destination(self):
        """(name, NED point) to return to, per RTL_TYPE, the closest (horizontally) of the candidates:
        0 home and rally points, 1 rally points and the mission's landing (home if none), 2 the
        mission's landing (else home), 3 all three. Every return flies the direct path."""
        ctx = self.ctx
        kind = int(ctx.params["RTL_TYPE"])
        home = ctx.home
        candidates = []
        if kind in (0, 3):
            candidates.append(("home", home.pos_ned_m))
        if kind in (0, 1, 3) and ctx.rally is not None:
            for i, p in enumerate(ctx.rally.points):
                alt = home.alt_amsl_m + p.alt_m if p.relative else p.alt_m
                candidates.append((f"rally point {i}", ctx.to_local(p.lat_deg, p.lon_deg, alt)))
        if kind in (1, 2, 3):
            landing = self._mission_landing()
            if landing is not None:
                candidates.append(("the mission landing", landing))
        if not candidates:
            return "home", home.pos_ned_m
        n, e_, _ = ctx.estimate.pos_ned_m
        return min(candidates, key=lambda c: (c[1][0] - n) ** 2 + (c[1][1] - e_) ** 2)

    def _mission_landing(self):
        """Where the stored mission lands (its last NAV_LAND item), in NED, or None."""
        ctx = self.ctx
        for it in reversed(ctx.mission.items):
            if it.command == ms.NAV_LAND and not (it.x == 0 and it.y == 0):
                alt = ctx.home.alt_amsl_m + it.z if it.frame in ms.RELATIVE_FRAMES else it.z
                return ctx.to_local(it.lat_deg, it.lon_deg, alt)
        return None

    def _start_leg(self, target) -> None:
        p = self.ctx.params
        self.approach = Approach(self.ctx.estimate.pos_ned_m, target, self.ctx.cruise.get(),
                                 p["MPC_Z_V_AUTO_UP"], p["MPC_Z_V_AUTO_DN"], p["MPC_ACC_HOR"])

    def update(self, t_us: int, dt: float):
        ctx = self.ctx
        pos, vel, acc = self.approach.update(dt)
        if self.approach.done:
            dest = self.destination
            if self.phase == "climb":
                self.phase = "return"
                self._start_leg((dest[0], dest[1], self.return_z))
            elif self.phase == "return":
                self.phase = "land"
                self.xy = (dest[0], dest[1])
        if self.phase == "land":
            v = ctx.params["MPC_LAND_SPEED"]
            return TrajectorySetpoint(t_us, (self.xy[0], self.xy[1], NAN), (0.0, 0.0, v), (NAN, NAN, NAN),
                                      self.yaw, NAN)
        return TrajectorySetpoint(t_us, pos, vel, acc, self.yaw, NAN)

    @property
    def landing(self) -> bool:  # type: ignore[override]
        return self.phase == "land"
