"""AUTO.MISSION: fly the stored mission item by item as PX4's navigator does, reporting progress.

- Position items (WAYPOINT, LOITER_TIME, LOITER_UNLIM, TAKEOFF, LAND): a straight leg at the cruise
  speed to the item's position; altitude AMSL (GLOBAL frames) or above home (RELATIVE_ALT frames);
  lat/lon 0,0 = "here". Reached within the item's acceptance radius (WAYPOINT param2 > 0, else
  NAV_ACC_RAD) and 0.8 m vertically (NAV_MC_ALT_RAD), with the item's heading (param4, when
  given; NaN keeps the heading) within 12 degrees; then it holds param1 seconds (WAYPOINT,
  LOITER_TIME). LOITER_UNLIM holds there for good (never reached, as PX4). An item with
  autocontinue 0 is reported reached and then held until the mission is restarted or moved on.
- TAKEOFF climbs vertically to the item's altitude, but at least MIS_TAKEOFF_ALT above the ground
  (landed) or home (in the air), never descending. A mission started on the ground whose item is a
  waypoint or loiter climbs the same way first. LAND flies over the point at the current altitude,
  then descends until the land detector fires (the mission is then complete).
- RETURN_TO_LAUNCH completes the mission and hands over to the return mode (AUTO.RTL), as PX4's
  navigator issues it as a command: MAVSDK's return-to-launch-after-mission relies on it.
- NAV_DELAY holds in place param1 seconds. DO_CHANGE_SPEED changes the cruise speed. DO_JUMP jumps
  to item param1, param2 times (then goes on past it), counted per jump item until the mission
  is replaced or restarted; camera / gimbal items are accepted and skipped. At most
  STEPS_PER_TICK such items are taken per tick, so a loop of them cannot stall the navigator.
- At the end (no RTL item): "Mission finished, holding", holding where it ended.

What is refused before flying (upload, start) is in fcu/mission/feasibility.py and store.py.
"""

from __future__ import annotations

import math

from ..mission import store as ms
from ..topics import NAN, TrajectorySetpoint
from .base import Approach, Mode, wrap_pi
from .rtl import Rtl

ALT_ACCEPT_M = 0.8  # PX4 NAV_MC_ALT_RAD
YAW_ACCEPT_RAD = math.radians(12.0)
STEPS_PER_TICK = 64
HEADED = (ms.NAV_WAYPOINT, ms.NAV_LOITER_TIME, ms.NAV_LOITER_UNLIM)  # items whose param4 is a heading
CLIMB_FIRST = HEADED  # started on the ground at one of these: a vertical takeoff first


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
            m.jump_counts = {}
        m.state = ms.STATE_ACTIVE
        self.version = m.version
        self.jumps = m.jumps
        self.takeoff_for = None
        self.then = None  # set to the return mode by a RETURN_TO_LAUNCH item
        self.completed_text = ""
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
        alt = ctx.home.alt_amsl_m + it.z if it.frame in ms.RELATIVE_FRAMES else it.z
        if it.x == 0 and it.y == 0:
            n, e_ = e.pos_ned_m[0], e.pos_ned_m[1]
        else:
            n, e_, _ = ctx.to_local(it.lat_deg, it.lon_deg, alt)
        return (n, e_, ctx.ref_alt_amsl_m() - alt)

    def _takeoff_z(self, it: ms.MissionItem) -> float:
        """PX4's takeoff altitude: the item's, at least MIS_TAKEOFF_ALT above the ground (landed) or home."""
        ctx = self.ctx
        e = ctx.estimate
        base = e.pos_ned_m[2] if ctx.landed else ctx.home.pos_ned_m[2]
        z = min(self._target_ned(it)[2], base - ctx.params["MIS_TAKEOFF_ALT"])
        return min(z, e.pos_ned_m[2])  # never down

    def _skip_immediate(self) -> bool:
        """Take the items that fly nothing (speed, payload, jumps); False if the per-tick limit stopped it."""
        ctx = self.ctx
        m = ctx.mission
        for _ in range(STEPS_PER_TICK):
            if m.current >= len(m.items):
                return True
            it = m.items[m.current]
            if it.command == ms.DO_JUMP:
                done = m.jump_counts.get(m.current, 0)
                if done < int(it.param2):
                    m.jump_counts[m.current] = done + 1
                    m.current = int(it.param1)
                else:
                    m.current += 1
                continue
            if it.command not in ms.IMMEDIATE_COMMANDS:
                return True
            if it.command == ms.DO_CHANGE_SPEED:
                ctx.cruise.set(it.param2 if it.param2 > 0 else None)
            # Payload items (camera, gimbal): nothing to do on this vehicle.
            self._reached(m.current)
            m.current += 1
        return False

    def _start_item(self, t_us: int) -> None:
        ctx = self.ctx
        m = ctx.mission
        e = ctx.estimate
        self.hold_until_us = None
        self.approach = None
        self.phase = "fly"
        if not self._skip_immediate():
            self.phase = "skip"  # more of them next tick
            self.target = e.pos_ned_m
            return
        if m.current >= len(m.items):
            self._finish(t_us)
            return
        it = m.items[m.current]
        if it.command == ms.NAV_DELAY:
            self.target = e.pos_ned_m
            self._leg(self.target)
            self.phase = "hold"
            self.hold_until_us = t_us + int(it.param1 * 1e6)
            return
        if it.command == ms.NAV_RETURN_TO_LAUNCH:
            self._reached(m.current)
            m.state = ms.STATE_COMPLETE
            self.phase = "done"
            self.hold = e.pos_ned_m
            self.then = Rtl.name
            self.completed_text = "Mission finished, returning to launch"
            self.completed = True
            return
        if ctx.landed and it.command in CLIMB_FIRST and self.takeoff_for != (m.version, m.current):
            # PX4: a mission started on the ground whose item is not a takeoff climbs
            # vertically first, to max(MIS_TAKEOFF_ALT, the item's altitude).
            self.takeoff_for = (m.version, m.current)
            self.target = (e.pos_ned_m[0], e.pos_ned_m[1], self._takeoff_z(it))
            self._leg(self.target, ctx.params["MPC_TKO_SPEED"])
            self.phase = "takeoff"
            ctx.event(6, "Mission: taking off first")
            return
        target = self._target_ned(it)
        if it.command == ms.NAV_TAKEOFF:
            target = (e.pos_ned_m[0], e.pos_ned_m[1], self._takeoff_z(it))
        if it.command == ms.NAV_LAND:
            # Fly over the landing point at the current altitude, then descend.
            target = (target[0], target[1], e.pos_ned_m[2])
        if it.command in HEADED and math.isfinite(it.param4):
            self.yaw = wrap_pi(math.radians(it.param4))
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
        if not m.items[m.current].autocontinue:
            self.phase = "wait"  # PX4: a reached item without autocontinue is held
            return
        m.current += 1
        self._start_item(t_us)

    def _finish(self, t_us: int) -> None:
        m = self.ctx.mission
        m.state = ms.STATE_COMPLETE
        m.current = max(0, len(m.items) - 1)
        self.phase = "done"  # PX4 reports "mission finished" and loiters there
        self.hold = self.ctx.estimate.pos_ned_m
        self.ctx.event(6, "Mission finished, holding")

    def _hold(self, t_us: int, pos) -> TrajectorySetpoint:
        return TrajectorySetpoint(t_us, tuple(pos), (0.0, 0.0, 0.0), (NAN, NAN, NAN), self.yaw, NAN)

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
                return self._hold(t_us, self.hold)
            m.state = ms.STATE_ACTIVE
            self._start_item(t_us)
        if self.phase == "skip":
            self._start_item(t_us)
            if self.phase == "skip":
                return self._hold(t_us, self.target)
        if self.phase == "done":
            return self._hold(t_us, self.hold)
        if self.approach is not None and self.speed_version != ctx.cruise.version:
            self.approach.set_speed_xy(ctx.cruise.get())
            self.speed_version = ctx.cruise.version
        pos, vel, acc = self.approach.update(dt)
        it = m.items[m.current]
        e = ctx.estimate
        if self.phase == "land":
            return TrajectorySetpoint(t_us, (self.xy[0], self.xy[1], NAN), (0.0, 0.0, ctx.params["MPC_LAND_SPEED"]),
                                      (NAN, NAN, NAN), self.yaw, NAN)
        if self.phase == "takeoff" and self.approach.done:
            if abs(e.pos_ned_m[2] - self.target[2]) <= ALT_ACCEPT_M:
                self._start_item(t_us)
                return self.update(t_us, 0.0)
        elif self.phase == "fly" and self.approach.done and self._reached_position(it):
            if it.command == ms.NAV_LAND:
                self.phase = "land"
                self.xy = (self.target[0], self.target[1])
            elif it.command == ms.NAV_LOITER_UNLIM:
                self.phase = "loiter"  # for good
            elif it.command in (ms.NAV_WAYPOINT, ms.NAV_LOITER_TIME) and it.param1 > 0:
                self.phase = "hold"
                self.hold_until_us = t_us + int(it.param1 * 1e6)
            else:
                self._advance(t_us)
                return self.update(t_us, 0.0)
        elif self.phase == "hold" and t_us >= self.hold_until_us:
            self._advance(t_us)
            return self.update(t_us, 0.0)
        return TrajectorySetpoint(t_us, pos, vel, acc, self.yaw, NAN)

    def _reached_position(self, it: ms.MissionItem) -> bool:
        e = self.ctx.estimate
        dx = e.pos_ned_m[0] - self.target[0]
        dy = e.pos_ned_m[1] - self.target[1]
        dz = e.pos_ned_m[2] - self.target[2]
        if it.command == ms.NAV_TAKEOFF:
            return abs(dz) <= ALT_ACCEPT_M
        radius = it.param2 if (it.command == ms.NAV_WAYPOINT and it.param2 > 0) else self.ctx.params["NAV_ACC_RAD"]
        yaw_ok = it.command not in HEADED or abs(wrap_pi(e.yaw_rad - self.yaw)) < YAW_ACCEPT_RAD
        return math.hypot(dx, dy) <= radius and abs(dz) <= ALT_ACCEPT_M and yaw_ok

    @property
    def landing(self) -> bool:  # type: ignore[override]
        """Descending onto a NAV_LAND point (EXTENDED_SYS_STATE: LANDING)."""
        return self.phase == "land"

    def on_landed(self, t_us: int) -> None:
        """The land detector fired during a NAV_LAND item: the mission is complete."""
        m = self.ctx.mission
        if self.phase == "land":
            self._reached(m.current)
            m.state = ms.STATE_COMPLETE
            self.phase = "done"
            self.hold = self.ctx.estimate.pos_ned_m
