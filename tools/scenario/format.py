"""The scenario file format (TOML) and its loader.

    name = "step-z"
    description = "..."
    airframe = "luukkonen"          # stock name or a path
    controller = "pid"              # pid (PX4 cascade) | euler-pid | backstepping   (ATT_CTRL_MODE 0/1/2)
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

Actions and their fields:
  arm, disarm (force = false), takeoff (alt_m = MIS_TAKEOFF_ALT), land, rtl, hold,
  mode (mode = "POSCTL"), param (name, value),
  offboard (pos_ned_m, vel_ned_m_s, yaw_deg; streamed at 10 Hz until offboard_stop or another offboard;
            the first one also switches to OFFBOARD),
  trajectory (name = "seed000"; streamed like offboard, reference for the assertions),
  attitude (roll_deg, pitch_deg, yaw_deg, thrust = hover if absent; SET_ATTITUDE_TARGET, streamed like offboard),
  offboard_stop, goto (ned_m: fly there in Hold via DO_REPOSITION),
  mission (items = [{cmd = "takeoff"|"waypoint"|"loiter"|"land"|"rtl"|"speed", ned_m/alt_m, hold_s, speed_m_s}]),
  mission_start, wind (wind_ned_m_s, gust_std_m_s), fault (name = "motor1_efficiency"|"gps_lost"|..., value)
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

BUILTIN_DIR = os.path.join(os.path.dirname(__file__), "builtin")
PERIOD_US = 4000
CONTROLLERS = {"pid": 0, "euler-pid": 1, "backstepping": 2, "seed001": 3}
MOTOR_MODELS = ("lag", "dc", "ideal")
INITIAL_KEYS = ("initial_pos_ned_m", "initial_vel_ned_m_s", "initial_attitude_deg", "initial_rates_deg_s")
ACTIONS = {"arm", "disarm", "takeoff", "land", "rtl", "hold", "mode", "param", "offboard", "trajectory", "attitude",
           "offboard_stop", "goto", "mission", "mission_start", "wind", "fault"}
ASSERT_KEYS = {"signal", "ref", "after_s", "before_s", "max_abs_error", "rmse_max", "max_deviation", "min", "max",
               "final_abs_error", "overshoot_pct_max", "settle_s_max", "step_t", "settle_band_pct", "name"}
CHECK_KEYS = ASSERT_KEYS - {"signal", "ref", "after_s", "before_s", "step_t", "settle_band_pct", "name"}


class ScenarioError(ValueError):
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
        """Parameters to set before the first step: the controller choice, the preset, then [params]."""
        out = {"ATT_CTRL_MODE": CONTROLLERS[self.controller]}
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


def list_builtin() -> list[str]:
    return sorted(f[:-5] for f in os.listdir(BUILTIN_DIR) if f.endswith(".toml"))


def load(name_or_path: str, **overrides) -> Scenario:
    """A built-in scenario by name, or a TOML file; keyword overrides (seed=..., airframe=...) win."""
    path = name_or_path
    if not os.path.exists(path):
        path = os.path.join(BUILTIN_DIR, f"{name_or_path}.toml")
        if not os.path.exists(path):
            raise ScenarioError(f"no scenario {name_or_path!r} (built-in: {', '.join(list_builtin())})")
    try:
        with open(path, "rb") as f:
            raw = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise ScenarioError(f"cannot read scenario {path}: {e}") from None
    raw.update({k: v for k, v in overrides.items() if v is not None})
    return parse(raw, path)


def parse(raw: dict, path: str = "<scenario>") -> Scenario:
    def fail(msg):
        raise ScenarioError(f"{path}: {msg}")

    known = {"name", "description", "airframe", "controller", "preset", "duration_s", "seed", "home", "noise",
             "wind_ned_m_s", "gust_std_m_s", "params", "events", "assert", "tolerances", "motor_model",
             "initial_rates_random_deg_s", *INITIAL_KEYS}
    unknown = set(raw) - known
    if unknown:
        fail(f"unknown keys {sorted(unknown)}")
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
    if len(sc.home) != 3 or len(sc.wind_ned_m_s) != 3:
        fail("home and wind_ned_m_s need three numbers")
    _initial_state(sc, raw, fail)
    if sc.duration_s <= 0:
        fail("duration_s must be positive")
    for i, ev in enumerate(raw.get("events", [])):
        if not isinstance(ev, dict) or "t" not in ev or "action" not in ev:
            fail(f"event {i}: needs t and action")
        action = ev["action"]
        if action not in ACTIONS:
            fail(f"event {i}: unknown action {action!r} (one of {sorted(ACTIONS)})")
        t_us = _to_period(float(ev["t"]))
        if not 0 <= t_us <= sc.duration_us:
            fail(f"event {i}: t = {ev['t']} outside the scenario's 0..{sc.duration_s} s")
        sc.events.append(Event(t_us, action, {k: v for k, v in ev.items() if k not in ("t", "action")}))
    sc.events.sort(key=lambda e: e.t_us)  # stable: same-time events keep file order
    for i, a in enumerate(raw.get("assert", [])):
        bad = set(a) - ASSERT_KEYS
        if bad or "signal" not in a:
            fail(f"assertion {i}: needs a signal; unknown keys {sorted(bad)}")
        checks = {k: float(a[k]) for k in CHECK_KEYS if k in a}
        if not checks:
            fail(f"assertion {i}: nothing to check (one of {sorted(CHECK_KEYS)})")
        if ("overshoot_pct_max" in checks or "settle_s_max" in checks) and "step_t" not in a:
            fail(f"assertion {i}: step checks need step_t")
        sc.assertions.append(Assertion(a["signal"], checks, a.get("ref"), float(a.get("after_s", 0.0)),
                                       float(a.get("before_s", math.inf)),
                                       float(a["step_t"]) if "step_t" in a else None,
                                       a.get("name", ""), float(a.get("settle_band_pct", 2.0))))
    return sc


def _initial_state(sc: Scenario, raw: dict, fail) -> None:
    """motor_model and the initial_* keys, validated; the random rates drawn from the scenario's seed."""
    if "motor_model" in raw:
        if raw["motor_model"] not in MOTOR_MODELS:
            fail(f"motor_model {raw['motor_model']!r}: expected one of {', '.join(MOTOR_MODELS)}")
        sc.motor_model = raw["motor_model"]
    for key in INITIAL_KEYS:
        if key in raw:
            v = raw[key]
            if not (isinstance(v, list) and len(v) == 3 and all(_finite(x) for x in v)):
                fail(f"{key} must be three finite numbers (got {v!r})")
            setattr(sc, key, tuple(float(x) for x in v))
    if sc.initial_pos_ned_m[2] > 0.0:
        fail(f"initial_pos_ned_m: down = {sc.initial_pos_ned_m[2]} is below the ground (z > 0)")
    roll, pitch, _ = sc.initial_attitude_deg
    if not (-180.0 <= roll <= 180.0 and -90.0 < pitch < 90.0):
        fail(f"initial_attitude_deg: roll in [-180, 180], pitch in (-90, 90) (got {roll}, {pitch})")
    spread = raw.get("initial_rates_random_deg_s", 0.0)
    if not (_finite(spread) and 0.0 <= spread <= 2000.0):
        fail(f"initial_rates_random_deg_s must be a number in [0, 2000] (got {spread!r})")
    if spread:
        import numpy as np

        draw = np.random.default_rng([sc.seed, 1]).uniform(-spread, spread, 3)  # 1: this draw's stream
        sc.initial_rates_deg_s = tuple(r + float(d) for r, d in zip(sc.initial_rates_deg_s, draw))


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
