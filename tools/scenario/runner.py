"""Fly a scenario on a driver: the same event schedule in MIL (in-process) and PIL (processes + MAVLink).

The runner advances vehicle time to each event time (and, while an offboard setpoint or a
trajectory is active, to every 100 ms boundary, where it re-sends the setpoint as a
companion computer would stream it), applies what is due there, and at the end collects the
step logs. Because both drivers apply inputs at the same vehicle times, through the same
firmware translation code, MIL and PIL runs are comparable sample by sample.

A scenario with `start_from` first restores its snapshot (`driver.start_from`); its times then
count from the snapshot's time t0, and its [params] and wind, where given, apply at t0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from pymavlink.dialects.v20 import common as mavlink

from fcuemu.iolib.wire import FAILURE_TYPES, FAILURE_UNITS, FAULTS, PX4_MODES

from .assertions import REF_AXES
from .format import Scenario, ScenarioError
from .trajectories import TRAJECTORIES

STREAM_PERIOD_US = 100_000  # offboard setpoints at 10 Hz (vehicle time)
AVOID_REPLAN_US = 1_000_000  # an avoid event looks again (and may replan) every second
STREAMING = ("offboard", "trajectory", "attitude", "avoid")  # actions whose setpoint is re-sent until replaced
NAN = math.nan
_EARTH_R = 6378137.0
# SET_POSITION_TARGET_LOCAL_NED type_mask: ignore acceleration and yaw rate; position + velocity + yaw used.
TYPE_MASK_POS_VEL_YAW = (1 << 6) | (1 << 7) | (1 << 8) | (1 << 11)


@dataclass
class RunLog:
    """What a run produced: per-step arrays, references, events the vehicle reported."""

    sim: dict
    fcu: dict
    ref: dict
    command_results: list = field(default_factory=list)  # (t_s, action, MAV_RESULT)
    texts: list = field(default_factory=list)
    t0_us: int = 0  # the vehicle time the scenario's times count from (a snapshot's)


def ned_to_global(home, ned):
    """A local offset from home as (lat_deg, lon_deg, alt_amsl_m), flat earth (missions, goto)."""
    lat = home[0] + math.degrees(ned[0] / _EARTH_R)
    lon = home[1] + math.degrees(ned[1] / (_EARTH_R * math.cos(math.radians(home[0]))))
    return lat, lon, home[2] - ned[2]


class ScenarioRunner:
    def __init__(self, scenario: Scenario, driver):
        self.sc = scenario
        self.d = driver
        self.stream = None  # ("offboard", (pos, vel, yaw)), ("trajectory", fn, t0_us), ("attitude", (r, p, y, T))
        self.ref = {"t_us": [], **{k: [] for k in REF_AXES}}
        self.results = []
        self.detections = []  # avoid events: (t_s, detections, path)

    # -- inputs -----------------------------------------------------------------------------------
    def _mode(self, name: str) -> int:
        if name not in PX4_MODES:
            raise ScenarioError(f"unknown mode {name!r}")
        main, sub = PX4_MODES[name]
        return self.d.command(mavlink.MAV_CMD_DO_SET_MODE, 1, main, sub)

    def _send_stream(self, t_us: int) -> None:
        kind = self.stream[0]
        ref = dict.fromkeys(REF_AXES, NAN)
        if kind == "attitude":
            roll, pitch, yaw, thrust = self.stream[1]
            self.d.offboard_attitude(roll, pitch, yaw, thrust)
            ref.update(roll=roll, pitch=pitch, yaw=yaw)
        else:
            if kind == "offboard":
                pos, vel, yaw = self.stream[1]
            elif kind == "avoid":  # seed 002's detour: the path's point now, its velocity as feed-forward
                follow, t0, down, yaw = self.stream[1], self.stream[2], self.stream[3], self.stream[4]
                if self._avoid_replan_due(t_us):
                    follow, t0 = self._avoid_plan(follow((t_us - t0) / 1e6)[0], yaw, t_us)
                    self.stream = ("avoid", follow, t0, down, yaw)
                (n, e), (vn, ve), _ = follow((t_us - t0) / 1e6)
                pos, vel = (n, e, down), (vn, ve, 0.0)
            else:
                fn, t0 = self.stream[1], self.stream[2]
                pos, vel, yaw = fn((t_us - t0) / 1e6)
            self.d.offboard_local(pos, vel, yaw)
            ref.update(x=pos[0], y=pos[1], z=pos[2], yaw=yaw)
        for k, v in ref.items():
            self.ref[k].append(v)
        self.ref["t_us"].append(t_us)

    def _apply(self, ev) -> None:
        d, a, act = self.d, ev.args, ev.action
        result = mavlink.MAV_RESULT_ACCEPTED
        if act == "arm":
            result = d.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196 if a.get("force") else 0)
        elif act == "disarm":
            result = d.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196 if a.get("force") else 0)
        elif act == "takeoff":
            if "alt_m" in a:
                d.set_param("MIS_TAKEOFF_ALT", float(a["alt_m"]))
            result = d.command(mavlink.MAV_CMD_NAV_TAKEOFF)
        elif act == "land":
            result = d.command(mavlink.MAV_CMD_NAV_LAND)
        elif act == "rtl":
            result = d.command(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)
        elif act == "hold":
            result = self._mode("AUTO.LOITER")
        elif act == "mode":
            result = self._mode(a["mode"])
        elif act == "param":
            d.set_param(a["name"], a["value"])
        elif act in STREAMING:
            was_streaming = self.stream is not None
            if act == "offboard":
                yaw = math.radians(a["yaw_deg"]) if "yaw_deg" in a else NAN
                self.stream = ("offboard", (tuple(a["pos_ned_m"]), tuple(a.get("vel_ned_m_s", (NAN,) * 3)), yaw))
            elif act == "attitude":
                self.stream = ("attitude", (math.radians(a.get("roll_deg", 0.0)), math.radians(a.get("pitch_deg", 0.0)),
                                            math.radians(a.get("yaw_deg", 0.0)), float(a.get("thrust", NAN))))
            elif act == "avoid":
                self.stream = self._avoid(a, ev.t_us)
            else:
                name = a.get("name", "seed000")
                if name not in TRAJECTORIES:
                    raise ScenarioError(f"unknown trajectory {name!r}")
                self.stream = ("trajectory", TRAJECTORIES[name][0], ev.t_us)
            self._send_stream(ev.t_us)
            if not was_streaming:
                result = self._mode("OFFBOARD")
        elif act == "offboard_stop":
            self.stream = None
        elif act == "goto":
            lat, lon, alt = ned_to_global(self.sc.home, a["ned_m"])
            result = d.command_int(mavlink.MAV_CMD_DO_REPOSITION, mavlink.MAV_FRAME_GLOBAL_INT, -1, 1, 0, NAN,
                                   int(round(lat * 1e7)), int(round(lon * 1e7)), alt)
        elif act == "mission":
            d.upload_mission(self._mission_items(a["items"]))
        elif act == "mission_start":
            result = d.command(mavlink.MAV_CMD_MISSION_START, 0, 0)
        elif act == "wind":
            d.set_wind(tuple(a.get("wind_ned_m_s", (0, 0, 0))), float(a.get("gust_std_m_s", 0.0)))
        elif act == "fault" and "unit" in a:  # MAV_CMD_INJECT_FAILURE, as a ground station sends it
            result = d.command(mavlink.MAV_CMD_INJECT_FAILURE, FAILURE_UNITS[a["unit"]], FAILURE_TYPES[a["type"]],
                               int(a.get("instance", 0)))
        elif act == "fault":
            if a["name"] not in FAULTS:
                raise ScenarioError(f"unknown fault {a['name']!r} (one of {sorted(FAULTS)})")
            d.set_fault(a["name"], float(a.get("value", 1.0)))
        self.results.append((ev.t_us / 1e6, act, result))

    def _avoid(self, a: dict, t_us: int):
        """Seed 002's navigation from the offboard hover point: detect the obstacles in the vehicle's
        range image (OBSTACLE_DISTANCE as a client reads it), plan boundary points around them to
        the goal, fly the path at speed_m_s (tools/avoidance.py)."""
        if self.stream is None or self.stream[0] != "offboard":
            raise ScenarioError(f"{self.sc.name}: avoid at {t_us / 1e6:g} s needs an offboard hover first "
                                "(the point it starts from)")
        pos, _, yaw = self.stream[1]
        yaw = 0.0 if math.isnan(yaw) else yaw
        self._avoid_cfg = a
        self._known = []
        follow, t0 = self._avoid_plan((pos[0], pos[1]), yaw, t_us)
        return ("avoid", follow, t0, float(a["goal_ned_m"][2]), yaw)

    def _avoid_plan(self, here, yaw: float, t_us: int):
        """Detect (from `here`, the point the vehicle is flying), merge with what was seen, plan to the goal."""
        from ..avoidance import PathFollower, Pose, RangeScan, merge, plan_path, scan_from_obstacle_distance
        from ..detector import DETECTORS

        a = self._avoid_cfg
        msg = self.d.obstacle_distance()
        scan = scan_from_obstacle_distance(msg) if msg is not None else RangeScan((), (), 0.0, 0.0)
        found = DETECTORS[a.get("detector", "geometric")]().detect(scan, Pose(here[0], here[1], yaw))
        self._known = merge(self._known, found)
        goal = a["goal_ned_m"]
        path = plan_path(here, (goal[0], goal[1]), self._known, float(a.get("clearance_m", 1.5)))
        self.detections.append((t_us / 1e6, list(self._known), path))
        self._last_plan_us = t_us
        return PathFollower(here, path, float(a.get("speed_m_s", 1.0))), t_us

    def _avoid_replan_due(self, t_us: int) -> bool:
        follow, t0 = self.stream[1], self.stream[2]
        return (t_us - self._last_plan_us >= AVOID_REPLAN_US and follow.on_last_leg((t_us - t0) / 1e6)
                and not follow((t_us - t0) / 1e6)[2])

    def _mission_items(self, items):
        """Scenario mission items -> MAVLink mission item tuples (frame GLOBAL_RELATIVE_ALT_INT)."""
        out = []
        for i, it in enumerate(items):
            cmd = it["cmd"]
            ned = it.get("ned_m", (0.0, 0.0, -float(it.get("alt_m", 0.0))))
            lat, lon, _ = ned_to_global(self.sc.home, ned)
            alt_rel = -ned[2] if "ned_m" in it else float(it.get("alt_m", 0.0))
            x, y = int(round(lat * 1e7)), int(round(lon * 1e7))
            if cmd == "takeoff":
                row = (mavlink.MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 0.0, NAN, 0, 0, alt_rel)
            elif cmd == "waypoint":
                row = (mavlink.MAV_CMD_NAV_WAYPOINT, float(it.get("hold_s", 0.0)), float(it.get("radius_m", 0.0)),
                       0.0, NAN, x, y, alt_rel)
            elif cmd == "loiter":
                row = (mavlink.MAV_CMD_NAV_LOITER_TIME, float(it.get("hold_s", 5.0)), 0.0, 0.0, NAN, x, y, alt_rel)
            elif cmd == "land":
                row = (mavlink.MAV_CMD_NAV_LAND, 0.0, 0.0, 0.0, NAN, x, y, 0.0)
            elif cmd == "rtl":
                row = (mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0)
            elif cmd == "speed":
                row = (mavlink.MAV_CMD_DO_CHANGE_SPEED, 1.0, float(it["speed_m_s"]), -1.0, 0.0, 0, 0, 0.0)
            else:
                raise ScenarioError(f"mission item {i}: unknown cmd {cmd!r}")
            out.append((i, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT) + row)
        return out

    # -- the run ---------------------------------------------------------------------------------
    def _start_from(self) -> int:
        """Restore the scenario's snapshot; set what the scenario gives on top of it. Returns t0."""
        sc, d = self.sc, self.d
        t0 = d.start_from(sc.start_from)
        if "params" in sc.given:
            for name, value in sc.params.items():
                d.set_param(name, value)
        if sc.given & {"wind_ned_m_s", "gust_std_m_s"}:
            d.set_wind(sc.wind_ned_m_s, sc.gust_std_m_s)
        return t0

    def run(self) -> RunLog:
        t0 = self._start_from() if self.sc.start_from else 0
        end = t0 + self.sc.duration_us
        events = [replace(ev, t_us=ev.t_us + t0) for ev in self.sc.events]
        i = 0
        next_stream = None
        while True:
            t_event = events[i].t_us if i < len(events) else end
            t = min(t_event, next_stream if next_stream is not None else end, end)
            self.d.run_to(t)
            streamed = False
            while i < len(events) and events[i].t_us == t:
                ev = events[i]
                i += 1
                starts_stream = ev.action in STREAMING
                self._apply(ev)
                if starts_stream:
                    next_stream = t + STREAM_PERIOD_US
                    streamed = True
                elif ev.action == "offboard_stop":
                    next_stream = None
            if self.stream is not None and next_stream is not None and t == next_stream and not streamed:
                self._send_stream(t)
                next_stream = t + STREAM_PERIOD_US
            if self.stream is None:
                next_stream = None
            if t >= end and i >= len(events):
                break
        sim, fcu = self.d.logs()
        return RunLog(sim, fcu, self._reference_arrays(sim), self.results, self.d.texts(), t0)

    def _reference_arrays(self, sim) -> dict:
        """The streamed reference held between updates, sampled at the sim's step times."""
        import numpy as np

        t = sim["t_us"]
        out = {}
        if not self.ref["t_us"]:
            return {f"ref_{k}": np.full(len(t), np.nan) for k in REF_AXES}
        rt = np.array(self.ref["t_us"], dtype=float)
        idx = np.searchsorted(rt, t, side="right") - 1
        for k in REF_AXES:
            vals = np.array(self.ref[k], dtype=float)
            arr = np.where(idx >= 0, vals[np.clip(idx, 0, None)], np.nan)
            out[f"ref_{k}"] = arr
        return out
