"""The commander: arming state machine, flight-mode switching, home, landed state, failsafes.

Everything the outside world asks of the vehicle (MAVLink commands, a MIL
scenario) comes through these methods and gets a CommandResult with the reason
for a refusal, which the MAVLink layer also sends as STATUSTEXT (as PX4 does:
"Arming denied: ...").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..modes import MODES, BOOT_MODE
from . import checks
from .failsafe import DISARM, TERMINATE, Failsafe
from .land_detector import LandDetector
from .result import OK, CommandResult, denied, rejected, UNSUPPORTED

# MAV_LANDED_STATE
LANDED_UNDEFINED, ON_GROUND, IN_AIR, TAKEOFF, LANDING = range(5)
MANUAL_STALE_S = 0.5


@dataclass(slots=True)
class Home:
    valid: bool = False
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_amsl_m: float = 0.0
    pos_ned_m: tuple = (0.0, 0.0, 0.0)
    yaw_rad: float = 0.0
    version: int = 0


class Commander:
    def __init__(self, fw):
        self.fw = fw
        self.modes = {name: cls(fw) for name, cls in MODES.items()}
        self.mode = self.modes[BOOT_MODE]
        self.armed = False
        self.armed_since_us = -1
        self.landed = True
        self.landed_since_us = 0
        self.took_off = False
        self.failsafe: str | None = None
        self.terminated = False
        self.check_failures: list[str] = ["starting"]
        self.land_detector = LandDetector(fw.params)
        self.failsafes = Failsafe(self)
        self.manual_time_us = -1
        self._last_t_us = 0
        self._announced_ready = False

    # -- state queries ----------------------------------------------------------
    @property
    def prearm_ok(self) -> bool:
        return not self.check_failures

    def manual_fresh(self, t_us: int) -> bool:
        return self.manual_time_us >= 0 and t_us - self.manual_time_us <= max(
            MANUAL_STALE_S, self.fw.params["COM_RC_LOSS_T"]) * 1e6

    @property
    def landed_state(self) -> int:
        if not self.armed or self.landed:
            return ON_GROUND
        if self.mode.name == "AUTO.TAKEOFF":
            return TAKEOFF
        if self.mode.name == "AUTO.LAND" or getattr(self.mode, "landing", False):
            return LANDING
        return IN_AIR

    # -- arming -------------------------------------------------------------
    def request_arm(self, t_us: int, force: bool = False) -> CommandResult:
        if self.armed:
            return OK
        if not force:
            if not self.landed:
                return denied("Arming denied: vehicle not landed")
            failures = checks.run_all(self.fw, t_us)
            if failures:
                return rejected("Arming denied: " + failures[0])
        self.armed = True
        self.armed_since_us = t_us
        self.took_off = False
        self.terminated = False
        self.failsafe = None
        self.failsafes.battery_level = 0
        self.fw.on_arm(t_us)
        if self.landed and self.fw.estimate.global_valid:
            self.set_home_here(t_us)
        self.mode.enter(t_us)  # the mode starts from where the vehicle is at arming
        self.fw.event(6, "Armed by external command" if not force else "Armed (forced)")
        return OK

    def request_disarm(self, t_us: int, force: bool = False, reason: str = "external command") -> CommandResult:
        if not self.armed:
            return OK
        if not force and not self.landed:
            return denied("Disarming denied: not landed")
        self.armed = False
        self.fw.on_disarm(t_us)
        self.fw.event(6, f"Disarmed by {reason}")
        return OK

    # -- modes ----------------------------------------------------------------
    def can_enter(self, name: str, t_us: int) -> str | None:
        """None if mode `name` may be selected now, else why not."""
        mode = self.modes.get(name)
        if mode is None:
            return f"unknown mode {name}"
        e = self.fw.estimate
        if mode.needs_local and not e.local_valid:
            return f"{name} needs a local position estimate"
        if mode.needs_global and not e.global_valid:
            return f"{name} needs a global position estimate"
        if mode.needs_home and not self.fw.home.valid:
            return f"{name} needs a home position"
        if mode.needs_manual and not self.manual_fresh(t_us):
            return f"{name} needs manual control input (MANUAL_CONTROL)"
        if mode.needs_offboard and not self.fw.offboard.fresh(t_us, self.fw.params["COM_OF_LOSS_T"]):
            return "OFFBOARD needs a setpoint stream already flowing"
        if name == "AUTO.MISSION" and not self.fw.mission.items:
            return "no mission uploaded"
        if name == "AUTO.TAKEOFF" and not self.armed:
            return "takeoff needs the vehicle armed"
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
        old = self.mode
        old.exit(t_us)
        self.mode = self.modes[name]
        self.mode.enter(t_us)
        self.fw.on_mode_change(old, self.mode, t_us)

    def trigger_failsafe(self, reason: str, action: str | None, t_us: int) -> None:
        if action is None:
            return
        if action == DISARM or action == TERMINATE:
            self.failsafe = reason
            self.request_disarm(t_us, force=True, reason=f"failsafe ({reason})")
            if action == TERMINATE:
                self.terminated = True
            return
        if self.mode.name == action and self.failsafe:
            return
        target = action
        why = self.can_enter(target, t_us)
        if why and target != "AUTO.LAND":
            self.fw.event(3, f"Failsafe: {target} not possible ({why}), landing")
            target = "AUTO.LAND"
        self.failsafe = reason
        self.fw.event(2, f"Failsafe: {reason}, switching to {target}")
        self._switch(target, t_us)

    # -- actions the outside asks for -------------------------------------------
    def takeoff(self, t_us: int, alt_amsl_m: float | None = None) -> CommandResult:
        if not self.armed:
            return rejected("Takeoff denied: vehicle not armed")
        why = self.can_enter("AUTO.TAKEOFF", t_us)
        if why:
            return rejected(f"Takeoff denied: {why}")
        if not self.landed and self.mode.name != "AUTO.TAKEOFF":
            # PX4 accepts a takeoff in the air as "climb/hold here": nothing to do.
            return OK
        if alt_amsl_m is not None and math.isfinite(alt_amsl_m):
            self.modes["AUTO.TAKEOFF"].target_alt_amsl_m = alt_amsl_m
        self.failsafe = None
        self._switch("AUTO.TAKEOFF", t_us)
        return OK

    def land(self, t_us: int) -> CommandResult:
        if not self.armed:
            return rejected("Land denied: vehicle not armed")
        return self.request_mode("AUTO.LAND", t_us)

    def rtl(self, t_us: int) -> CommandResult:
        if not self.armed:
            return rejected("Return denied: vehicle not armed")
        return self.request_mode("AUTO.RTL", t_us)

    def reposition(self, t_us: int, target_ned, yaw_rad: float | None, speed_m_s: float | None = None) -> CommandResult:
        if not self.armed or self.landed:
            return rejected("Reposition denied: vehicle not flying")
        if self.mode.name != "AUTO.LOITER":
            r = self.request_mode("AUTO.LOITER", t_us)
            if not r.ok:
                return r
        self.mode.reposition(target_ned, yaw_rad, speed_m_s)
        return OK

    def takeoff_done(self, t_us: int) -> None:
        self.fw.event(6, "Takeoff complete, holding")
        self._switch("AUTO.LOITER", t_us)

    def mission_done(self, t_us: int) -> None:
        pass  # the mission mode holds position itself; PX4 reports "mission finished" and loiters

    def set_home_here(self, t_us: int) -> None:
        fw = self.fw
        e = fw.estimate
        lat, lon, alt = fw.local_to_global(e.pos_ned_m)
        h = fw.home
        h.valid, h.lat_deg, h.lon_deg, h.alt_amsl_m = True, lat, lon, alt
        h.pos_ned_m, h.yaw_rad = e.pos_ned_m, e.yaw_rad
        h.version += 1

    # -- periodic -------------------------------------------------------------
    def update(self, t_us: int, thrust: float, run_checks: bool) -> None:
        fw = self.fw
        p = fw.params
        self._last_t_us = t_us
        was_landed = self.landed
        self.landed = self.land_detector.update(t_us, self.armed, fw.estimate, thrust)
        if was_landed and not self.landed:
            self.took_off = True
            fw.event(6, "Takeoff detected")
        if not was_landed and self.landed:
            self.landed_since_us = t_us
            fw.event(6, "Landing detected")
            if self.mode.name == "AUTO.MISSION":
                self.mode.landed(t_us)
        if not self.fw.home.valid and fw.estimate.global_valid and self.landed:
            self.set_home_here(t_us)
            fw.event(6, "Home position set")
        # Auto-disarm.
        if self.armed and self.landed:
            if self.took_off or self.mode.name in ("AUTO.LAND", "AUTO.RTL"):
                delay = p["COM_DISARM_LAND"]
                since = self.landed_since_us if self.took_off else self.armed_since_us
            else:
                delay = p["COM_DISARM_PRFLT"]
                since = self.armed_since_us
            if delay >= 0 and t_us - since >= delay * 1e6:
                self.request_disarm(t_us, force=True, reason="auto disarm after landing"
                                    if self.took_off else "auto disarm (no takeoff)")
                if self.took_off and self.mode.auto:
                    self._switch("AUTO.LOITER", t_us)
        if run_checks:
            self.check_failures = checks.run_all(fw, t_us)
            if not self._announced_ready and not self.check_failures:
                self._announced_ready = True
                fw.event(6, "Ready for takeoff!")
        if self.armed or self.failsafe is None:
            self.failsafes.update(t_us)
