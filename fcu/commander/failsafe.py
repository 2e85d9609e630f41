"""Failsafe conditions and actions (PX4's failsafe framework, the cases an emulator user meets).

Each condition is evaluated in vehicle time by the commander at its own rate.
When one triggers, the commander switches to the action's mode, records the
reason (`Commander.failsafe`), and tells the ground (STATUSTEXT). Leaving the
failsafe mode happens only on the user's command; the condition must have
cleared for modes that need what was lost.
"""

from __future__ import annotations

from ..modes import HOLD, LAND, RTL
from ..modes.posctl import Altctl

ALTCTL = Altctl.name

# Action names -> the mode they select (None: no mode change).
RETURN = RTL
DISARM, TERMINATE, WARN = "disarm", "terminate", None

DLL_ACTIONS = {0: WARN, 1: HOLD, 2: RETURN, 3: LAND, 5: TERMINATE, 6: DISARM}
RCL_ACTIONS = {1: HOLD, 2: RETURN, 3: LAND, 5: TERMINATE, 6: DISARM}
# GF_ACTION (PX4's geofence_violation_action); 0 means the fence is not even checked.
GF_ACTIONS = {1: WARN, 2: HOLD, 3: RETURN, 4: TERMINATE, 5: LAND}
# COM_OBL_RC_ACT: position/altitude/manual need sticks we may not have: Hold is the safe stand-in.
OBL_ACTIONS = {0: HOLD, 1: HOLD, 2: HOLD, 3: RETURN, 4: LAND, 5: HOLD, 6: TERMINATE, 7: DISARM}


class Failsafe:
    def __init__(self, commander):
        self.c = commander
        self.gcs_seen_us = -1  # last GCS HEARTBEAT, vehicle time
        self.gcs_lost = False
        self.battery_level = 0  # 0 ok, 1 low, 2 critical, 3 emergency
        self.position_lost_since = None

    # -- inputs ---------------------------------------------------------------
    def gcs_heartbeat(self, t_us: int) -> None:
        if self.gcs_lost:
            self.gcs_lost = False
            self.c.event(6, "Data link regained")
        self.gcs_seen_us = t_us

    # -- evaluation -------------------------------------------------------------
    def update(self, t_us: int) -> None:
        c, p = self.c, self.c.params
        bus = c.bus
        airborne = c.armed and not c.landed
        # GCS data link: only once a GCS was heard, and in vehicle time.
        if self.gcs_seen_us >= 0 and not self.gcs_lost and t_us - self.gcs_seen_us > p["COM_DL_LOSS_T"] * 1e6:
            self.gcs_lost = True
            action = DLL_ACTIONS.get(p["NAV_DLL_ACT"], WARN)
            c.event(3 if action else 4, "Connection to ground station lost")
            if airborne and action:
                c.trigger_failsafe("data link lost", action, t_us)
        # Offboard setpoint stream.
        if c.mode.needs_offboard and not bus.offboard_setpoint.fresh(t_us, p["COM_OF_LOSS_T"]):
            c.trigger_failsafe("offboard setpoints lost", OBL_ACTIONS.get(p["COM_OBL_RC_ACT"], HOLD), t_us)
        # Manual control in modes that need the sticks.
        if c.mode.needs_manual and c.armed and not c.manual_fresh(t_us):
            c.trigger_failsafe("manual control lost", RCL_ACTIONS.get(p["NAV_RCL_ACT"], RETURN), t_us)
        # Position estimate lost in a mode that needs it.
        if (c.mode.needs_local or c.mode.needs_global) and airborne and not bus.estimate.local_valid:
            if self.position_lost_since is None:
                self.position_lost_since = t_us
            elif t_us - self.position_lost_since >= p["COM_POS_FS_DELAY"] * 1e6:
                # PX4: in position control COM_POSCTL_NAVL picks altitude control (the pilot flies on)
                # or a landing; the autonomous modes descend (Land needs no position).
                manual = c.mode.needs_manual and p["COM_POSCTL_NAVL"] == 0 and c.manual_fresh(t_us)
                c.trigger_failsafe("position estimate lost", ALTCTL if manual else LAND, t_us)
        else:
            self.position_lost_since = None
        self._battery(t_us, airborne)

    def geofence_breach(self, t_us: int, status) -> None:
        """A breach began (fcu/commander/geofence.py): say which limit, act per GF_ACTION while flying."""
        c = self.c
        what = ("maximum distance from home" if status.max_dist_triggered else
                "maximum altitude" if status.max_alt_triggered else "fence")
        action = GF_ACTIONS.get(status.action)
        c.event(2 if action else 4, f"Geofence breached: {what}")
        if c.armed and not c.landed and action:
            c.trigger_failsafe("geofence breached", action, t_us)

    def _battery(self, t_us: int, airborne: bool) -> None:
        c, p = self.c, self.c.params
        b = c.bus.battery
        if not b.valid:
            return
        level = 0
        if b.remaining < p["BAT_EMERGEN_THR"]:
            level = 3
        elif b.remaining < p["BAT_CRIT_THR"]:
            level = 2
        elif b.remaining < p["BAT_LOW_THR"]:
            level = 1
        if level <= self.battery_level:
            return
        self.battery_level = level
        pct = 100 * b.remaining
        act = p["COM_LOW_BAT_ACT"]
        if level == 1:
            c.event(4, f"Low battery: {pct:.0f}% remaining")
        elif level == 2:
            c.event(2, f"Critical battery: {pct:.0f}% remaining")
            if airborne and act == 3:
                c.trigger_failsafe("critical battery", RETURN, t_us)
            elif airborne and act == 2:
                c.trigger_failsafe("critical battery", LAND, t_us)
        else:
            c.event(1, f"Emergency battery: {pct:.0f}% remaining, landing")
            if airborne and act in (2, 3):
                c.trigger_failsafe("emergency battery", LAND, t_us)
