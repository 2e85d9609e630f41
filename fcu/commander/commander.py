"""The commander: arming state machine, flight-mode switching, home, landed state, failsafes.

Everything the outside world asks of the vehicle (MAVLink commands, a MIL scenario) comes
through these methods and gets a CommandResult with the reason for a refusal, which the
MAVLink layer also sends as STATUSTEXT (as PX4 does: "Arming denied: ..."). What the
commander decided is published as `vehicle_status` (and `home`) on the bus whenever it
changes and at every commander tick. What it does in a mode is chosen by the mode's
attributes (fcu/modes/base.py), never by the mode's name.
"""

from __future__ import annotations

import math

from ..modes import BOOT_MODE, HOLD, LAND, MODES, ORBIT, RTL, TAKEOFF
from ..topics import Home, VehicleStatus
from ..mission.fence import FenceStore
from . import checks, failure_detector, health
from .failsafe import DISARM, TERMINATE, Failsafe
from .failure_detector import FailureDetector
from .sensor_faults import SensorFaults
from .geofence import GeofenceMonitor
from .land_detector import LandDetector
from .result import OK, CommandResult, denied, rejected, UNSUPPORTED

# MAV_LANDED_STATE
LANDED_UNDEFINED, ON_GROUND, IN_AIR, TAKEOFF_STATE, LANDING = range(5)
MANUAL_STALE_S = 0.5


class Commander:
    def __init__(self, ctx):
        self.ctx = ctx  # fcu/modes/context.py ModeContext: the bus, parameters, mission, frame, events
        self.bus = ctx.bus
        self.params = ctx.params
        self.modes = {name: cls(ctx) for name, cls in MODES.items()}
        self.mode = self.modes[BOOT_MODE]
        self.armed = False
        self.armed_since_us = -1
        self.landed = True
        self.landed_since_us = 0
        self.took_off = False
        self.failsafe: str | None = None
        self.terminated = False
        self.check_failures: list[str] = ["starting"]
        self.land_detector = LandDetector(self.params)
        self.failsafes = Failsafe(self)
        self.sensor_faults = SensorFaults(self)
        self.failure_detector = FailureDetector(self.params)
        self.failure_flags = 0
        self.takeoff_us = -1
        self._fd_handled = False
        self.geofence = GeofenceMonitor(ctx.fence if ctx.fence is not None else FenceStore(), self.params, ctx.frame)
        self._fence_version = self.geofence.fence.version
        self.health = 0
        self.calibrating = False  # a sensor calibration runs (set by the calibration service): arming refused
        self._announced_ready = False
        self._publish(0)

    def event(self, severity: int, text: str) -> None:
        self.ctx.event(severity, text)

    # -- state queries ----------------------------------------------------------
    @property
    def prearm_ok(self) -> bool:
        return not self.check_failures

    def manual_fresh(self, t_us: int) -> bool:
        t_manual = self.bus.manual_control.time_us
        return t_manual >= 0 and t_us - t_manual <= max(MANUAL_STALE_S, self.params["COM_RC_LOSS_T"]) * 1e6

    @property
    def landed_state(self) -> int:
        if not self.armed or self.landed:
            return ON_GROUND
        if self.mode.taking_off:
            return TAKEOFF_STATE
        if self.mode.landing:
            return LANDING
        return IN_AIR

    def _publish(self, t_us: int) -> None:
        m = self.mode
        self.bus.vehicle_status = VehicleStatus(
            time_us=t_us, armed=self.armed, armed_since_us=self.armed_since_us, mode_name=m.name,
            custom_mode=m.custom_mode, auto=m.auto, manual_input=m.needs_manual, in_mission=m.needs_mission,
            landed=self.landed, landed_since_us=self.landed_since_us, landed_state=self.landed_state,
            failsafe=self.failsafe, terminated=self.terminated, prearm_ok=self.prearm_ok, health=self.health,
            failure_flags=self.failure_flags)

    # -- arming -------------------------------------------------------------
    def request_arm(self, t_us: int, force: bool = False) -> CommandResult:
        if self.armed:
            return OK
        if not force:
            if not self.landed:
                return denied("Arming denied: vehicle not landed")
            failures = checks.run_all(self, t_us)
            if failures:
                return rejected("Arming denied: " + failures[0])
        self.armed = True
        self.armed_since_us = t_us
        self.took_off = False
        self.takeoff_us = -1
        self.terminated = False
        self.failsafe = None
        self.failsafes.battery_level = 0
        if self.landed and self.bus.estimate.global_valid:
            self.set_home_here(t_us)
        self.mode.enter(t_us)  # the mode starts from where the vehicle is at arming
        self.event(6, "Armed by external command" if not force else "Armed (forced)")
        self._publish(t_us)
        return OK

    def request_disarm(self, t_us: int, force: bool = False, reason: str = "external command") -> CommandResult:
        if not self.armed:
            return OK
        if not force and not self.landed:
            return denied("Disarming denied: not landed")
        self.armed = False
        self.event(6, f"Disarmed by {reason}")
        self._publish(t_us)
        return OK

    def cut_motors(self, t_us: int, reason: str) -> None:
        """The sensor link is gone: disarm at once, whatever the state, and say why."""
        self.armed = False
        self.event(2, reason)
        self._publish(t_us)

    # -- modes ----------------------------------------------------------------
    def can_enter(self, name: str, t_us: int) -> str | None:
        """None if mode `name` may be selected now, else why not."""
        mode = self.modes.get(name)
        if mode is None:
            return f"unknown mode {name}"
        e = self.bus.estimate
        if mode.needs_local and not e.local_valid:
            return f"{name} needs a local position estimate"
        if mode.needs_global and not e.global_valid:
            return f"{name} needs a global position estimate"
        if mode.needs_home and not self.bus.home.valid:
            return f"{name} needs a home position"
        if mode.needs_manual and not self.manual_fresh(t_us):
            return f"{name} needs manual control input (MANUAL_CONTROL)"
        if mode.needs_offboard and not self.bus.offboard_setpoint.fresh(t_us, self.params["COM_OF_LOSS_T"]):
            return "OFFBOARD needs a setpoint stream already flowing"
        if mode.needs_mission:
            if not self.ctx.mission.items:
                return "no mission uploaded"
            why = self.ctx.mission.start_refusal(self.landed)
            if why:
                return why
        if mode.needs_armed and not self.armed:
            return f"{name} needs the vehicle armed"
        return None

    def request_mode(self, name: str, t_us: int) -> CommandResult:
        if name not in self.modes:
            return CommandResult(UNSUPPORTED, f"mode {name} not supported")
        if name == self.mode.name:
            return OK
        why = self.can_enter(name, t_us)
        if why:
            return rejected(f"Mode change to {name} denied: {why}")
        self.failsafe = None  # the user takes control back
        self._switch(name, t_us)
        return OK

    def _switch(self, name: str, t_us: int) -> None:
        self.mode.exit(t_us)
        self.mode = self.modes[name]
        self.mode.completed = False
        self.mode.enter(t_us)
        self.event(6, f"Flight mode: {name}")
        self._publish(t_us)

    def mode_completed(self, t_us: int) -> None:
        """The navigator saw the mode complete (e.g. takeoff reached its altitude): on to its `then`."""
        mode = self.mode
        if mode.completed and mode.then is not None:
            if mode.completed_text:
                self.event(6, mode.completed_text)
            self._switch(mode.then, t_us)

    def trigger_failsafe(self, reason: str, action: str | None, t_us: int) -> None:
        if action is None:
            return
        if action == DISARM or action == TERMINATE:
            self.failsafe = reason
            if action == TERMINATE:
                self.terminated = True
            self.request_disarm(t_us, force=True, reason=f"failsafe ({reason})")
            self._publish(t_us)
            return
        if self.mode.name == action and self.failsafe:
            return
        target = action
        why = self.can_enter(target, t_us)
        if why and target != LAND:
            self.event(3, f"Failsafe: {target} not possible ({why}), landing")
            target = LAND
        self.failsafe = reason
        self.event(2, f"Failsafe: {reason}, switching to {target}")
        self._switch(target, t_us)

    def gcs_heartbeat(self, t_us: int) -> None:
        self.failsafes.gcs_heartbeat(t_us)

    # -- actions the outside asks for -------------------------------------------
    def takeoff(self, t_us: int, alt_amsl_m: float | None = None) -> CommandResult:
        if not self.armed:
            return rejected("Takeoff denied: vehicle not armed")
        why = self.can_enter(TAKEOFF, t_us)
        if why:
            return rejected(f"Takeoff denied: {why}")
        if not self.landed and not self.mode.taking_off:
            # PX4 accepts a takeoff in the air as "climb/hold here": nothing to do.
            return OK
        if alt_amsl_m is not None and math.isfinite(alt_amsl_m):
            self.modes[TAKEOFF].target_alt_amsl_m = alt_amsl_m
        self.failsafe = None
        self._switch(TAKEOFF, t_us)
        return OK

    def land(self, t_us: int) -> CommandResult:
        if not self.armed:
            return rejected("Land denied: vehicle not armed")
        return self.request_mode(LAND, t_us)

    def rtl(self, t_us: int) -> CommandResult:
        if not self.armed:
            return rejected("Return denied: vehicle not armed")
        return self.request_mode(RTL, t_us)

    def reposition(self, t_us: int, target_ned, yaw_rad: float | None, speed_m_s: float | None = None) -> CommandResult:
        if not self.armed or self.landed:
            return rejected("Reposition denied: vehicle not flying")
        if not self.mode.repositions:
            r = self.request_mode(HOLD, t_us)
            if not r.ok:
                return r
        self.mode.reposition(target_ned, yaw_rad, speed_m_s)
        return OK

    def orbit(self, t_us: int, request) -> CommandResult:
        """MAV_CMD_DO_ORBIT: into the orbit mode with `request`, or change the running orbit (PX4's orbit task)."""
        if not self.armed or self.landed:
            return rejected("Orbit denied: vehicle not flying")
        fresh = not self.mode.orbits
        target = self.modes[ORBIT] if fresh else self.mode
        why = target.refusal(request, fresh)
        if why:
            return denied(why)
        if fresh:
            r = self.request_mode(ORBIT, t_us)
            if not r.ok:
                return r
        self.mode.orbit(request, t_us)
        return OK

    def set_home_here(self, t_us: int) -> None:
        e = self.bus.estimate
        lat, lon, alt = self.ctx.to_global(e.pos_ned_m)
        self.bus.home = Home(True, lat, lon, alt, e.pos_ned_m, e.yaw_rad, self.bus.home.version + 1)

    def set_home(self, t_us: int, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> None:
        h = self.bus.home
        self.bus.home = Home(True, lat_deg, lon_deg, alt_amsl_m, self.ctx.to_local(lat_deg, lon_deg, alt_amsl_m),
                             h.yaw_rad, h.version + 1)

    # -- periodic -------------------------------------------------------------
    def update(self, t_us: int, run_checks: bool) -> None:
        bus = self.bus
        p = self.params
        was_landed = self.landed
        self.landed = self.land_detector.update(t_us, self.armed, bus.estimate, bus.torque_setpoint.thrust_norm)
        if was_landed and not self.landed:
            self.took_off = True
            self.takeoff_us = t_us
            self.event(6, "Takeoff detected")
        if not was_landed and self.landed:
            self.landed_since_us = t_us
            self.event(6, "Landing detected")
            self.mode.on_landed(t_us)
        if not bus.home.valid and bus.estimate.global_valid and self.landed:
            self.set_home_here(t_us)
            self.event(6, "Home position set")
        # Auto-disarm.
        if self.armed and self.landed:
            if self.took_off or self.mode.disarms_when_landed:
                delay = p["COM_DISARM_LAND"]
                since = self.landed_since_us if self.took_off else self.armed_since_us
            else:
                delay = p["COM_DISARM_PRFLT"]
                since = self.armed_since_us
            if delay >= 0 and t_us - since >= delay * 1e6:
                self.request_disarm(t_us, force=True, reason="auto disarm after landing"
                                    if self.took_off else "auto disarm (no takeoff)")
                if self.took_off and self.mode.auto:
                    self._switch(HOLD, t_us)
        if run_checks:
            self.check_failures = checks.run_all(self, t_us)
            if not self._announced_ready and not self.check_failures:
                self._announced_ready = True
                self.event(6, "Ready for takeoff!")
        if self.armed or self.failsafe is None:
            self.failsafes.update(t_us)
        self.sensor_faults.update(t_us)
        self._failure_detector(t_us)
        if self.geofence.fence.version != self._fence_version:
            self._load_fence()
        if self.geofence.due(t_us):
            last = bus.geofence_status
            status = bus.geofence_status = self.geofence.check(t_us, bus.estimate, bus.gps, bus.home, last)
            if status.breached and not last.breached:
                self.failsafes.geofence_breach(t_us, status)
        self.health = health.flags(self, t_us)
        self._publish(t_us)

    def _failure_detector(self, t_us: int) -> None:
        """PX4's Commander on the failure detector's attitude bits: a lockdown right after takeoff
        (COM_LKDOWN_TKO), later a flight termination unless CBRK_FLIGHTTERM disables it; always said."""
        flags = self.failure_flags = self.failure_detector.update(t_us, self.bus.estimate, self.armed)
        if not flags:
            self._fd_handled = False if not self.armed else self._fd_handled
            return
        if self._fd_handled:
            return
        self._fd_handled = True
        what = failure_detector.describe(flags)
        tko = self.params["COM_LKDOWN_TKO"]
        if self.takeoff_us >= 0 and self.took_off and t_us - self.takeoff_us < tko * 1e6:
            self.event(0, f"Critical failure detected: lockdown ({what})")
            self.trigger_failsafe(f"attitude failure ({what}), lockdown", TERMINATE, t_us)
        elif failure_detector.flight_termination_enabled(self.params):
            self.event(0, f"Critical failure detected: terminate flight ({what})")
            self.trigger_failsafe(f"attitude failure ({what})", TERMINATE, t_us)
        else:
            self.event(0, f"Critical failure detected: {what} beyond FD_FAIL_R / FD_FAIL_P "
                          "(flight termination disabled by CBRK_FLIGHTTERM)")

    def _load_fence(self) -> None:
        """A new fence: keep only the shapes PX4 would keep, those that hold home and, while flying with
        GF_ACTION set, the vehicle (PX4's checkHomeRequirementsForGeofence / ...CurrentPosition...)."""
        gf = self.geofence
        self._fence_version = gf.fence.version
        bus = self.bus
        est, home = bus.estimate, bus.home
        keep = []
        for i, shape in enumerate(gf.fence.shapes):
            if home.valid and est.global_valid and not gf.shape_contains(est, i, home.pos_ned_m[0], home.pos_ned_m[1]):
                self.event(2, "Geofence invalid, doesn't contain Home position")
                continue
            pos = gf.position(est, bus.gps)
            if (self.params["GF_ACTION"] != 0 and not self.landed and pos is not None
                    and not gf.shape_contains(est, i, pos[0], pos[1])):
                self.event(2, "Geofence invalid, doesn't contain current vehicle position")
                continue
            keep.append(shape)
        if len(keep) != len(gf.fence.shapes):
            gf.fence.keep_shapes(keep)
