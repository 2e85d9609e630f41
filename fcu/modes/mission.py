"""AUTO.MISSION: fly the stored mission item by item, reporting progress; Hold when it ends."""

from __future__ import annotations

import math

from ..mission import store as ms
from ..topics import NAN, TrajectorySetpoint
from .base import Approach, Mode, wrap_pi

ALT_ACCEPT_M = 0.8  # PX4 NAV_MC_ALT_RAD


class Mission(Mode):
    name = "AUTO.MISSION"
    needs_local = True
    needs_global = True
    needs_home = True
    needs_mission = True
    can_arm = True
    auto = True
    idles_on_touchdown = True
    phase = "done"

    def enter(self, t_us: int) -> None:
        m = self.ctx.mission
        if m.state == ms.STATE_COMPLETE:
            m.current = 0
        m.state = ms.STATE_ACTIVE
        self.version = m.version
        self.jumps = m.jumps
        self.takeoff_for = None
        self.yaw = self.ctx.estimate.yaw_rad
        self._start_item(t_us)

    def exit(self, t_us: int) -> None:
        m = self.ctx.mission
        if m.state == ms.STATE_ACTIVE:
            m.state = ms.STATE_PAUSED

    # -- items ----------------------------------------------------------------
    def _target_ned(self, it: ms.MissionItem):
        ctx = self.ctx
        e = ctx.estimate
        if it.frame in ms.RELATIVE_FRAMES:
            alt = ctx.home.alt_amsl_m + it.z
        else:
            alt = it.z
        if it.x == 0 and it.y == 0:  # PX4: lat/lon 0 means "here"
            n, e_ = e.pos_ned_m[0], e.pos_ned_m[1]
        else:
            n, e_, _ = ctx.to_local(it.lat_deg, it.lon_deg, alt)
        return (n, e_, ctx.ref_alt_amsl_m() - alt)

    def _start_item(self, t_us: int) -> None:
        ctx = self.ctx
        m = ctx.mission
        self.hold_until_us = None
        self.approach = None
        self.phase = "fly"
        while m.current < len(m.items) and m.items[m.current].command in ms.IMMEDIATE_COMMANDS:
            it = m.items[m.current]
            if it.command == ms.DO_CHANGE_SPEED:
                ctx.cruise.set(it.param2 if it.param2 > 0 else None)
            # Payload items (camera, gimbal): nothing to do on this vehicle.
            self._reached(m.current)
            m.current += 1
        if m.current >= len(m.items):
            self._finish(t_us)
            return
        it = m.items[m.current]
        e = ctx.estimate
        if it.command == ms.NAV_DELAY:
            self.target = e.pos_ned_m
            self._leg(self.target)
            self.phase = "hold"
            self.hold_until_us = t_us + int(it.param1 * 1e6)
            return
        if (ctx.landed and it.command in (ms.NAV_WAYPOINT, ms.NAV_LOITER_TIME)
                and self.takeoff_for != (m.version, m.current)):
            # PX4: a mission started on the ground whose item is not a takeoff climbs
            # vertically first, to max(MIS_TAKEOFF_ALT, the item's altitude).
            self.takeoff_for = (m.version, m.current)
            z = min(self._target_ned(it)[2], ctx.home.pos_ned_m[2] - ctx.params["MIS_TAKEOFF_ALT"])
            self.target = (e.pos_ned_m[0], e.pos_ned_m[1], min(z, e.pos_ned_m[2]))
            self._leg(self.target, ctx.params["MPC_TKO_SPEED"])
            self.phase = "takeoff"
            ctx.event(6, "Mission: taking off first")
            return
        if it.command == ms.NAV_RETURN_TO_LAUNCH:
            home = ctx.home.pos_ned_m
            z = min(e.pos_ned_m[2], home[2] - ctx.params["RTL_RETURN_ALT"])
            self.phase = "rtl-climb"
            self._leg((e.pos_ned_m[0], e.pos_ned_m[1], z))
            self.rtl_z = z
            return
        target = self._target_ned(it)
        if it.command == ms.NAV_TAKEOFF:
            target = (e.pos_ned_m[0], e.pos_ned_m[1], min(target[2], e.pos_ned_m[2]))
        if it.command == ms.NAV_LAND:
            # Fly over the landing point at the current altitude, then descend.
            target = (target[0], target[1], e.pos_ned_m[2])
        if it.command == ms.NAV_WAYPOINT and math.isfinite(it.param4):
            self.yaw = math.radians(it.param4)
        self.target = target
        self._leg(target)

    def _leg(self, target, up=None) -> None:
        ctx = self.ctx
        p = ctx.params
        m = ctx.mission
        if up is None:
            up = p["MPC_TKO_SPEED"] if m.items[m.current].command == ms.NAV_TAKEOFF else p["MPC_Z_V_AUTO_UP"]
        self.approach = Approach(ctx.estimate.pos_ned_m, target, ctx.cruise.get(), up,
                                 p["MPC_Z_V_AUTO_DN"], p["MPC_ACC_HOR"])
        self.speed_version = ctx.cruise.version

    def _reached(self, seq: int) -> None:
        self.ctx.mission.reached.append(seq)

    def _advance(self, t_us: int) -> None:
        m = self.ctx.mission
        self._reached(m.current)
        m.current += 1
        self._start_item(t_us)

    def _finish(self, t_us: int) -> None:
        m = self.ctx.mission
        m.state = ms.STATE_COMPLETE
        m.current = max(0, len(m.items) - 1)
        self.phase = "done"  # PX4 reports "mission finished" and loiters: hold_here from now on
        self.ctx.event(6, "Mission finished, holding")

    # -- tick -----------------------------------------------------------------
    def update(self, t_us: int, dt: float):
        ctx = self.ctx
        m = ctx.mission
        if m.version != self.version or m.jumps != self.jumps:  # new mission or MISSION_SET_CURRENT
            if m.version != self.version:
                m.current = 0
            self.version, self.jumps = m.version, m.jumps
            if not m.items:
                self._finish(t_us)
                return self.hold_here(t_us)
            m.state = ms.STATE_ACTIVE
            self._start_item(t_us)
        if self.phase == "done":
            return self.hold_here(t_us)
        if self.approach is not None and self.speed_version != ctx.cruise.version:
            self.approach.set_speed_xy(ctx.cruise.get())
            self.speed_version = ctx.cruise.version
        pos, vel, acc = self.approach.update(dt)
        it = m.items[m.current]
        e = ctx.estimate
        land_speed = ctx.params["MPC_LAND_SPEED"]
        if self.phase in ("land", "rtl-land"):
            return TrajectorySetpoint(t_us, (self.xy[0], self.xy[1], NAN), (0.0, 0.0, land_speed),
                                      (NAN, NAN, NAN), self.yaw, NAN)
        if self.phase == "takeoff" and self.approach.done:
            if abs(e.pos_ned_m[2] - self.target[2]) <= ALT_ACCEPT_M:
                self._start_item(t_us)
                return self.update(t_us, 0.0) if self.phase != "done" else self.hold_here(t_us)
        elif self.phase == "rtl-climb" and self.approach.done:
            home = ctx.home.pos_ned_m
            self.phase = "rtl-return"
            self._leg((home[0], home[1], self.rtl_z))
        elif self.phase == "rtl-return" and self.approach.done:
            self.phase = "rtl-land"
            self.xy = (ctx.home.pos_ned_m[0], ctx.home.pos_ned_m[1])
        elif self.phase == "fly" and self.approach.done:
            dx = e.pos_ned_m[0] - self.target[0]
            dy = e.pos_ned_m[1] - self.target[1]
            dz = e.pos_ned_m[2] - self.target[2]
            radius = it.param2 if (it.command == ms.NAV_WAYPOINT and it.param2 > 0) else ctx.params["NAV_ACC_RAD"]
            if it.command == ms.NAV_TAKEOFF:
                radius = math.inf
            yaw_ok = abs(wrap_pi(e.yaw_rad - self.yaw)) < math.radians(12.0) or it.command != ms.NAV_WAYPOINT
            if math.hypot(dx, dy) <= radius and abs(dz) <= ALT_ACCEPT_M and yaw_ok:
                if it.command == ms.NAV_LAND:
                    self.phase = "land"
                    self.xy = (self.target[0], self.target[1])
                elif it.command in (ms.NAV_WAYPOINT, ms.NAV_LOITER_TIME) and it.param1 > 0:
                    self.phase = "hold"
                    self.hold_until_us = t_us + int(it.param1 * 1e6)
                else:
                    self._advance(t_us)
                    return self.update(t_us, 0.0) if self.phase != "done" else self.hold_here(t_us)
        elif self.phase == "hold" and t_us >= self.hold_until_us:
            self._advance(t_us)
            return self.update(t_us, 0.0) if self.phase != "done" else self.hold_here(t_us)
        return TrajectorySetpoint(t_us, pos, vel, acc, self.yaw, NAN)

    @property
    def landing(self) -> bool:  # type: ignore[override]
        """Descending onto a NAV_LAND or a mission RTL point (EXTENDED_SYS_STATE: LANDING)."""
        return self.phase in ("land", "rtl-land")

    def on_landed(self, t_us: int) -> None:
        """The land detector fired during a NAV_LAND / RTL item: the mission is complete."""
        m = self.ctx.mission
        if self.phase in ("land", "rtl-land"):
            self._reached(m.current)
            m.state = ms.STATE_COMPLETE
            self.phase = "done"
