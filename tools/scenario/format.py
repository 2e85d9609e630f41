"""The scenario file format (TOML) and its loader.

    name = "step-z"
    description = "..."
    airframe = "luukkonen"          # stock name or a path
    controller = "pid"              # pid (PX4 cascade) | euler-pid | backstepping   (ATT_CTRL_MODE 0/1/2)
    [[obstacles]]                   # optional: obstacles on the ground plane (sim/world.py), N, E in m
    type = "cylinder"               #   cylinder: center_ne_m, radius_m, height_m
    center_ne_m = [10, 0]           #   box: center_ne_m, size_m = [length, width, height], yaw_deg
    radius_m = 1.0
    height_m = 8.0
    [range_sensor]                  # optional: a rangefinder ring / forward depth sensor (OBSTACLE_DISTANCE)
    rate_hz = 10.0                  #   fov_deg (360: a ring), sectors (<= 72), max_range_m, min_range_m,
    sectors = 72                    #   noise_std_m (seeded; none when noise = false)
    preset = ""                     # optional gain preset: "seed000" (usable backstepping c1..c6 of seed 000),
                                    #   "seed000-table3" (its Table III as printed; needs motor_model = "ideal")
    duration_s = 25.0
    seed = 0
    home = [47.397742, 8.545594, 488.0]
    noise = true
    wind_ned_m_s = [0, 0, 0]
    gust_std_m_s = 0.0
    motor_model = "ideal"           # optional: lag | dc | ideal (no motor dynamics) instead of the airframe's
    initial_pos_ned_m = [0, 0, -10] # optional state at t = 0 (default: at rest on the ground at home);
    initial_vel_ned_m_s = [0, 0, 0] #   above the ground the rotors start at hover speed
    initial_attitude_deg = [0, 0, 0]        # roll, pitch, yaw
    initial_rates_deg_s = [0, 0, 0]         # body p, q, r (FRD)
    initial_rates_random_deg_s = 300.0      # added: uniform in +-this per axis, drawn from `seed`
    [params]                        # set before the first control step
    MPC_XY_VEL_MAX = 5.0
    [[events]]                      # applied at vehicle time t (rounded to the 4 ms period)
    t = 1.0
    action = "arm"                  # see ACTIONS
    [[assert]]                      # checked on the flight (true state unless the signal says est_/sp_)
    signal = "alt"
    after_s = 10.0
    max_deviation = 0.1
    [tolerances]                    # PIL: per signal group, see tools/pil/compare.py
    position = { abs = 1e-4 }
    start_from = "hover-10m.fcuemu-snapshot"   # optional: start from a snapshot (path relative to this file)

A scenario with `start_from` starts in the snapshot's state (in the air, mid-mission, ...): its
times (events, duration_s, assertion windows) count from the snapshot's time; [params] and
wind_ned_m_s / gust_std_m_s, where given, apply right after the restore; seed, home, noise,
controller and preset are the snapshot's and may not be given. The airframe must be the
snapshot's (checked when the file is read).

Actions and their fields:
  arm, disarm (force = false), takeoff (alt_m = MIS_TAKEOFF_ALT), land, rtl, hold,
  mode (mode = "POSCTL"), param (name, value),
  offboard (pos_ned_m, vel_ned_m_s, yaw_deg; streamed at 10 Hz until offboard_stop or another offboard;
            the first one also switches to OFFBOARD),
  trajectory (name = "seed000"; streamed like offboard, reference for the assertions),
  attitude (roll_deg, pitch_deg, yaw_deg, thrust = hover if absent; SET_ATTITUDE_TARGET, streamed like offboard),
  avoid (goal_ned_m, speed_m_s = 1, clearance_m = 1.5, detector = "geometric" | "learned" (onnxruntime):
         seed 002's navigation from the
         offboard hover point: the obstacles found in the range image, boundary points around them, the path
         flown at speed_m_s; tools/avoidance.py),
  offboard_stop, goto (ned_m: fly there in Hold via DO_REPOSITION),
  mission (items = [{cmd = "takeoff"|"waypoint"|"loiter"|"land"|"rtl"|"speed", ned_m/alt_m, hold_s, speed_m_s}]),
  mission_start, wind (wind_ned_m_s, gust_std_m_s),
  fault: a failure as MAV_CMD_INJECT_FAILURE injects it (unit = "gyro"|"accel"|"mag"|"baro"|"gps"|"battery"|
         "motor"|"rc_signal"|"mavlink_signal"|..., type = "off"|"stuck"|"garbage"|"wrong"|"ok"|..., instance = 0;
         FAILURES.md lists what is applied; a scenario with one sets SYS_FAILURE_EN = 1), or a plant fault
         (name = "motor1_efficiency"|"gps_lost"|..., value)
Assertion fields: signal, ref (a signal name or a number; default the scenario reference `ref_<axis>`),
  after_s / before_s (window), and one or more of: max_abs_error, rmse_max, max_deviation (from the
  window's mean), min, max, final_abs_error, overshoot_pct_max + settle_s_max (a step at `step_t`;
  settled = inside settle_band_pct (default 2 %) of the step around the final value), name (for reports).
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field

from fcuemu.iolib.argtypes import InputError

from .schema import CONTROLLERS, INITIAL_KEYS

BUILTIN_DIR = os.path.join(os.path.dirname(__file__), "builtin")
PERIOD_US = 4000
ACTIONS = {"arm", "disarm", "takeoff", "land", "rtl", "hold", "mode", "param", "offboard", "trajectory", "attitude", "avoid",
           "offboard_stop", "goto", "mission", "mission_start", "wind", "fault"}
ASSERT_KEYS = {"signal", "ref", "after_s", "before_s", "max_abs_error", "rmse_max", "max_deviation", "min", "max",
               "final_abs_error", "overshoot_pct_max", "settle_s_max", "step_t", "settle_band_pct", "name"}
CHECK_KEYS = ASSERT_KEYS - {"signal", "ref", "after_s", "before_s", "step_t", "settle_band_pct", "name"}


class ScenarioError(InputError):
    pass


@dataclass
class Event:
    t_us: int
    action: str
    args: dict


@dataclass
class Assertion:
    signal: str
    checks: dict
    ref: object = None
    after_s: float = 0.0
    before_s: float = math.inf
    step_t: float | None = None
    name: str = ""
    settle_band_pct: float = 2.0


@dataclass
class Scenario:
    name: str
    airframe: str = "luukkonen"
    controller: str = "pid"
    preset: str = ""
    duration_s: float = 20.0
    seed: int = 0
    home: tuple = (47.397742, 8.545594, 488.0)
    noise: bool = True
    wind_ned_m_s: tuple = (0.0, 0.0, 0.0)
    gust_std_m_s: float = 0.0
    motor_model: str | None = None
    initial_pos_ned_m: tuple = (0.0, 0.0, 0.0)
    initial_vel_ned_m_s: tuple = (0.0, 0.0, 0.0)
    initial_attitude_deg: tuple = (0.0, 0.0, 0.0)
    initial_rates_deg_s: tuple = (0.0, 0.0, 0.0)
    params: dict = field(default_factory=dict)
    events: list = field(default_factory=list)
    assertions: list = field(default_factory=list)
    tolerances: dict = field(default_factory=dict)
    description: str = ""
    path: str = ""
    start_from: str = ""  # a snapshot file (absolute path once parsed)
    given: frozenset = frozenset()  # the keys the file gave (start_from: what applies after the restore)
    obstacles: list = field(default_factory=list)  # [[obstacles]] as given (sim/world.py's documents)
    range_sensor: dict | None = None

    def world_doc(self) -> dict:
        """The world of the scenario as sim/world.py's document ({} when it has none)."""
        doc = {}
        if self.obstacles:
            doc["obstacles"] = [dict(o) for o in self.obstacles]
        if self.range_sensor is not None:
            doc["range_sensor"] = dict(self.range_sensor)
        return doc

    def world(self):
        """A sim.world.World, or None (an open field: the plant computes nothing)."""
        doc = self.world_doc()
        if not doc:
            return None
        from fcuemu.sim.world import parse_world

        return parse_world(doc, self.path or self.name)

    @property
    def duration_us(self) -> int:
        return _to_period(self.duration_s)

    def initial_state(self) -> dict:
        """The state at t = 0 as sim.plant's PlantConfig fields (empty: at rest on the ground at home)."""
        if not any(any(getattr(self, k)) for k in INITIAL_KEYS):
            return {}
        from fcuemu.sim.plant import initial_state_fields

        return initial_state_fields(self.initial_pos_ned_m, self.initial_vel_ned_m_s, self.initial_attitude_deg,
                                    self.initial_rates_deg_s)

    def all_params(self) -> dict:
        """Parameters to set before the first step: the controller choice, the preset, then [params]
        (failure injection enabled when an event injects one)."""
        out = {"ATT_CTRL_MODE": CONTROLLERS[self.controller]}
        if any(e.action == "fault" and "unit" in e.args for e in self.events):
            out["SYS_FAILURE_EN"] = 1
        if self.preset:
            from ..airframes import PRESETS

            if self.controller not in PRESETS.get(self.preset, {}):
                have = ", ".join(f"{n} ({', '.join(c)})" for n, c in PRESETS.items())
                raise ScenarioError(f"{self.name}: no preset {self.preset!r} for controller {self.controller} "
                                    f"(presets: {have})")
            out.update(PRESETS[self.preset][self.controller])
        out.update(self.params)
        return out


def _to_period(t_s: float) -> int:
    return int(round(t_s * 1e6 / PERIOD_US)) * PERIOD_US


def _check_fault(i: int, ev: dict, fail) -> None:
    """A fault event names a failure (unit, type, instance) or a plant fault (name, value); the
    schema has checked each field, this checks the form."""
    from fcuemu.iolib.wire import FAILURE_TYPES

    if "name" not in ev and "unit" not in ev:
        fail(f"events[{i}]: a fault needs name (a plant fault) or unit and type (a failure)")
    form = {"unit", "type", "instance"} if "name" not in ev else {"name", "value"}
    for k in sorted(set(ev) - {"t", "action"} - form):
        fail(f"events[{i}].{k}: not a field of this fault (a fault has {', '.join(sorted(form))})")
    if "name" not in ev:
        if "type" not in ev:
            fail(f"events[{i}].type: missing (one of {', '.join(FAILURE_TYPES)})")


def list_builtin() -> list[str]:
    return sorted(f[:-5] for f in os.listdir(BUILTIN_DIR) if f.endswith(".toml"))


def load(name_or_path: str, **overrides) -> Scenario:
    """A built-in scenario by name, or a TOML file; keyword overrides (seed=..., airframe=...) win.

    Everything is checked here, before anything flies: every key and field (schema.py), the
    parameters against the firmware's definitions, the airframe (a stock name or a file)."""
    path = name_or_path
    if not os.path.exists(path):
        path = os.path.join(BUILTIN_DIR, f"{name_or_path}.toml")
        if not os.path.exists(path):
            from fcuemu.iolib.argtypes import suggest

            raise ScenarioError(f"no scenario {name_or_path!r}{suggest(name_or_path, list_builtin())} "
                                f"(built-in: {', '.join(list_builtin())}; or a TOML file)")
    if os.path.isdir(path):
        raise ScenarioError(f"scenario {path}: a directory, not a TOML file")
    try:
        with open(path, "rb") as f:
            raw = tomllib.load(f)
    except OSError as e:
        raise ScenarioError(f"cannot read scenario {path}: {e.strerror or e}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ScenarioError(f"scenario {path}: not valid TOML: {e}") from None
    raw.update({k: v for k, v in overrides.items() if v is not None})
    sc = parse(raw, path)
    _check_airframe(sc.airframe, path)
    return sc


def _check_airframe(airframe: str, path: str) -> None:
    from fcuemu.iolib.argtypes import suggest
    from fcuemu.sim.airframe import list_airframes

    stock = list_airframes()
    if airframe in stock or os.path.isfile(airframe):
        return
    raise ScenarioError(f"{path}: airframe: {airframe!r} is neither a stock airframe{suggest(airframe, stock)} "
                        f"({', '.join(stock)}) nor a file")


def parse(raw: dict, path: str = "<scenario>") -> Scenario:
    def fail(msg):
        raise ScenarioError(f"{path}: {msg}")

    from fcuemu.iolib.schema import SchemaError

    from .schema import check  # (ranges need the firmware's definitions: loaded on use)

    try:
        raw = check(raw, path)  # every key, type and range; parameters against the firmware's definitions
    except SchemaError as e:
        raise ScenarioError(str(e)) from None
    name = raw.get("name") or os.path.splitext(os.path.basename(path))[0]
    controller = raw.get("controller", "pid")
    if controller not in CONTROLLERS:
        fail(f"controller {controller!r}: expected one of {sorted(CONTROLLERS)}")
    sc = Scenario(name=name, airframe=str(raw.get("airframe", "luukkonen")), controller=controller,
                  preset=str(raw.get("preset", "")), duration_s=float(raw.get("duration_s", 20.0)),
                  seed=int(raw.get("seed", 0)), home=tuple(float(v) for v in raw.get("home", Scenario.home)),
                  noise=bool(raw.get("noise", True)),
                  wind_ned_m_s=tuple(float(v) for v in raw.get("wind_ned_m_s", (0, 0, 0))),
                  gust_std_m_s=float(raw.get("gust_std_m_s", 0.0)), params=dict(raw.get("params", {})),
                  tolerances=dict(raw.get("tolerances", {})), description=str(raw.get("description", "")),
                  path=path)
    sc.given = frozenset(raw)
    if "start_from" in raw:
        sc.start_from = _snapshot_file(sc, str(raw["start_from"]), path, fail)
    if sc.preset:
        sc.all_params()  # a preset the controller has not: say so now
    _initial_state(sc, raw, fail)
    sc.obstacles = [dict(o) for o in raw.get("obstacles", [])]
    sc.range_sensor = dict(raw["range_sensor"]) if "range_sensor" in raw else None
    for i, ev in enumerate(raw.get("events", [])):
        action = ev["action"]
        if action == "fault":
            _check_fault(i, ev, fail)
        t_us = _to_period(float(ev["t"]))
        if not 0 <= t_us <= sc.duration_us:
            fail(f"events[{i}].t: {ev['t']} is outside the scenario's 0..{sc.duration_s:g} s")
        sc.events.append(Event(t_us, action, {k: v for k, v in ev.items() if k not in ("t", "action")}))
    sc.events.sort(key=lambda e: e.t_us)  # stable: same-time events keep file order
    for i, a in enumerate(raw.get("assert", [])):
        checks = {k: float(a[k]) for k in CHECK_KEYS if k in a}
        if not checks:
            fail(f"assert[{i}]: nothing to check (add one of {', '.join(sorted(CHECK_KEYS))})")
        if ("overshoot_pct_max" in checks or "settle_s_max" in checks) and "step_t" not in a:
            fail(f"assert[{i}].step_t: missing (overshoot_pct_max and settle_s_max need it)")
        sc.assertions.append(Assertion(a["signal"], checks, a.get("ref"), float(a.get("after_s", 0.0)),
                                       float(a.get("before_s", math.inf)),
                                       float(a["step_t"]) if "step_t" in a else None,
                                       a.get("name", ""), float(a.get("settle_band_pct", 2.0))))
    return sc


# with start_from, the snapshot's: its vehicle, noise streams and state
SNAPSHOT_OWNS = ("seed", "home", "noise", "controller", "preset", "motor_model", *INITIAL_KEYS,
                 "initial_rates_random_deg_s", "obstacles", "range_sensor")


def _snapshot_file(sc: Scenario, name: str, path: str, fail) -> str:
    """start_from: the snapshot file (relative to the scenario's directory, else as given), checked
    now: readable, an intact fcuemu snapshot of this airframe."""
    from fcuemu.iolib import snapshot as snap

    from fcuemu.sim.airframe import AirframeError, load_airframe

    clash = sorted(set(SNAPSHOT_OWNS) & sc.given)
    if clash:
        fail(f"start_from: {', '.join(clash)} come(s) from the snapshot; remove {', '.join(clash)}")
    here = os.path.join(os.path.dirname(os.path.abspath(path)), name)
    found = here if os.path.exists(here) or os.path.isabs(name) else os.path.abspath(name)
    try:
        meta, _ = snap.read(found)
        snap.check_airframe(meta, load_airframe(sc.airframe).name, f"start_from {found}")
    except (snap.SnapshotError, AirframeError) as e:
        fail(str(e))
    return found


def _initial_state(sc: Scenario, raw: dict, fail) -> None:
    """motor_model and the initial_* keys (their types checked by the schema); the random rates
    drawn from the scenario's seed."""
    sc.motor_model = raw.get("motor_model", sc.motor_model)
    for key in INITIAL_KEYS:
        if key in raw:
            setattr(sc, key, tuple(float(x) for x in raw[key]))
    if sc.initial_pos_ned_m[2] > 0.0:
        fail(f"initial_pos_ned_m: down = {sc.initial_pos_ned_m[2]} is below the ground (z > 0)")
    roll, pitch, _ = sc.initial_attitude_deg
    if not (-180.0 <= roll <= 180.0 and -90.0 < pitch < 90.0):
        fail(f"initial_attitude_deg: roll in [-180, 180], pitch in (-90, 90) (got {roll}, {pitch})")
    spread = raw.get("initial_rates_random_deg_s", 0.0)
    if spread:
        import numpy as np

        draw = np.random.default_rng([sc.seed, 1]).uniform(-spread, spread, 3)  # 1: this draw's stream
        sc.initial_rates_deg_s = tuple(r + float(d) for r, d in zip(sc.initial_rates_deg_s, draw))
