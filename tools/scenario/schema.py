"""The scenario file's schema: every key, every event's fields, their types and ranges.

`check(raw, path)` returns the document or raises SchemaError naming the file, the key
path and what is allowed (iolib.schema); `check_params(values, where)` holds parameter
names and values to the firmware's own definitions (a misspelt name gets a "did you mean").
"""

from __future__ import annotations

from fcuemu.iolib import schema as s
from fcuemu.iolib.argtypes import suggest
from fcuemu.iolib.wire import FAILURE_TYPES, FAILURE_UNITS, FAULTS, PX4_MODES
from fcuemu.sim.airframe import MOTOR_MODELS
from fcuemu.sim.world import WORLD

CONTROLLERS = {"pid": 0, "euler-pid": 1, "backstepping": 2, "seed001": 3}  # -> ATT_CTRL_MODE
INITIAL_KEYS = ("initial_pos_ned_m", "initial_vel_ned_m_s", "initial_attitude_deg", "initial_rates_deg_s")
NUM = s.Num()
NONNEG = s.Num(0)
POS = s.Num(0, lo_open=True)
VEC3 = s.Vec(3)
HOME = s.Vec(3)  # components checked in `check` (latitude, longitude, altitude)
MISSION_CMDS = ("takeoff", "waypoint", "loiter", "land", "rtl", "speed")
TRAJECTORY_NAMES = ("seed000", "circle")
DETECTOR_NAMES = ("geometric", "learned")  # tools/detector DETECTORS

MISSION_ITEM = s.Table({"cmd": s.Str(MISSION_CMDS), "ned_m": VEC3, "alt_m": NUM, "hold_s": NONNEG,
                        "radius_m": NONNEG, "speed_m_s": POS}, required=("cmd",))

EVENTS = s.Tagged("action", {
    "arm": s.Table({"force": s.Bool()}),
    "disarm": s.Table({"force": s.Bool()}),
    "takeoff": s.Table({"alt_m": POS}),
    "land": s.Table({}),
    "rtl": s.Table({}),
    "hold": s.Table({}),
    "mode": s.Table({"mode": s.Str(tuple(PX4_MODES))}, required=("mode",)),
    "param": s.Table({"name": s.Str(nonempty=True), "value": NUM}, required=("name", "value")),
    "offboard": s.Table({"pos_ned_m": VEC3, "vel_ned_m_s": VEC3, "yaw_deg": NUM}, required=("pos_ned_m",)),
    "trajectory": s.Table({"name": s.Str(TRAJECTORY_NAMES)}),
    "attitude": s.Table({"roll_deg": s.Num(-180, 180), "pitch_deg": s.Num(-90, 90), "yaw_deg": NUM,
                         "thrust": s.Num(0, 1)}),
    "avoid": s.Table({"goal_ned_m": VEC3, "speed_m_s": s.Num(0, 20, lo_open=True), "clearance_m": s.Num(0, 50),
                      "detector": s.Str(DETECTOR_NAMES)}, required=("goal_ned_m",)),
    "offboard_stop": s.Table({}),
    "goto": s.Table({"ned_m": VEC3}, required=("ned_m",)),
    "mission": s.Table({"items": s.List(MISSION_ITEM, min_len=1)}, required=("items",)),
    "mission_start": s.Table({}),
    "wind": s.Table({"wind_ned_m_s": VEC3, "gust_std_m_s": NONNEG}),
    # a plant fault (name, value) or a failure (unit, type, instance); format.py checks the form
    "fault": s.Table({"name": s.Str(tuple(FAULTS)), "value": s.Num(0, 1), "unit": s.Str(tuple(FAILURE_UNITS)),
                      "type": s.Str(tuple(FAILURE_TYPES)), "instance": s.Num(0, 255, integer=True)}),
}, common={"t": NONNEG}, common_required=("t",))

ASSERTION = s.Table({
    "signal": s.Str(nonempty=True), "ref": s.Any(), "after_s": NONNEG, "before_s": NONNEG, "name": s.Str(),
    "max_abs_error": NONNEG, "rmse_max": NONNEG, "max_deviation": NONNEG, "min": NUM, "max": NUM,
    "final_abs_error": NONNEG, "overshoot_pct_max": NONNEG, "settle_s_max": POS, "step_t": NONNEG,
    "settle_band_pct": POS,
}, required=("signal",))

TOLERANCE = s.Table({"abs": NONNEG, "rel": NONNEG})


def scenario_schema() -> s.Table:
    from ..pil.compare import GROUPS
    from ..airframes import PRESETS

    return s.Table({
        "name": s.Str(), "description": s.Str(), "airframe": s.Str(nonempty=True), "controller": s.Str(tuple(CONTROLLERS)),
        "preset": s.Str(("", *PRESETS)), "duration_s": s.Num(0, 86_400, lo_open=True),
        "seed": s.Num(0, 2**63 - 1, integer=True), "home": HOME, "noise": s.Bool(), "wind_ned_m_s": VEC3,
        "gust_std_m_s": NONNEG, "params": s.Table({}, extra=NUM), "events": s.List(EVENTS),
        "assert": s.List(ASSERTION), "tolerances": s.Table({g: TOLERANCE for g in GROUPS}),
        "start_from": s.Str(nonempty=True), "motor_model": s.Str(MOTOR_MODELS),
        **{k: VEC3 for k in INITIAL_KEYS}, "initial_rates_random_deg_s": s.Num(0, 2000),
        "obstacles": WORLD.fields["obstacles"], "range_sensor": WORLD.fields["range_sensor"],
    })


def check(raw: dict, path: str) -> dict:
    """The document, or SchemaError at its first problem."""
    doc = s.check(raw, scenario_schema(), path)
    if "home" in doc:
        for i, (name, lo, hi) in enumerate((("latitude", -90, 90), ("longitude", -180, 180),
                                            ("altitude", -1000, 100_000))):
            s.Num(lo, hi).check(doc["home"][i], f"home[{i}] ({name})", _raiser(path))
    if "obstacles" in doc or "range_sensor" in doc:  # the checks beyond each field's (min below max range)
        from fcuemu.sim.world import parse_world

        parse_world({k: doc[k] for k in ("obstacles", "range_sensor") if k in doc}, path)
    check_params(doc.get("params", {}), f"{path}: params")
    for i, ev in enumerate(doc.get("events", [])):
        if ev["action"] == "param":
            check_params({ev["name"]: ev["value"]}, f"{path}: events[{i}]")
        for j, item in enumerate(ev.get("items", [])):
            if item["cmd"] == "speed" and "speed_m_s" not in item:
                raise s.SchemaError(f"{path}: events[{i}].items[{j}].speed_m_s: missing (a speed item needs it)")
    for i, ev in enumerate(doc.get("events", [])):
        if ev["action"] == "avoid" and ev.get("detector") == "learned":
            import importlib.util

            if importlib.util.find_spec("onnxruntime") is None:
                raise s.SchemaError(f"{path}: events[{i}].detector: the learned detector needs onnxruntime: "
                                    "pip install 'fcuemu[learned]'")
    for i, a in enumerate(doc.get("assert", [])):
        check_signal(a["signal"], f"{path}: assert[{i}].signal")
        if isinstance(a.get("ref"), str):
            check_signal(a["ref"], f"{path}: assert[{i}].ref")
        elif "ref" in a:
            NUM.check(a["ref"], f"assert[{i}].ref", _raiser(path))
    return doc


def _raiser(path: str):
    def fail(where, message):
        raise s.SchemaError(f"{path}: {where}: {message}")

    return fail


def check_params(values: dict, where: str) -> dict:
    """Parameter names known to the firmware, values of its type and in its range; SchemaError otherwise."""
    from fcuemu.fcu.params.registry import ParamError, all_definitions

    defs = all_definitions()
    out = {}
    for name, value in values.items():
        d = defs.get(name)
        if d is None:
            raise s.SchemaError(f"{where}.{name}: unknown parameter{suggest(name, defs)}")
        try:
            out[name] = d.check(value)
        except ParamError as e:
            raise s.SchemaError(f"{where}.{name}: {str(e).removeprefix(name + ': ')}") from None
    return out


def signal_names() -> set:
    """Every signal an assertion or metric can name: those assertions.signals makes of a run with the
    step logs' columns (so the names are the ones a run has, by construction)."""
    from types import SimpleNamespace

    import numpy as np

    from fcuemu.fcu.core import Firmware
    from fcuemu.sim.hilwire import STATE_LOG_COLUMNS

    from .assertions import REF_AXES, signals

    row = np.zeros(1)
    run = SimpleNamespace(sim={c: row for c in STATE_LOG_COLUMNS}, fcu={c: row for c in Firmware.LOG_COLUMNS},
                          ref={f"ref_{k}": row for k in REF_AXES})
    return set(signals(run))


_SIGNALS: set | None = None


def check_signal(name: str, where: str) -> None:
    global _SIGNALS
    if _SIGNALS is None:
        _SIGNALS = signal_names()
    if name not in _SIGNALS:
        raise s.SchemaError(f"{where}: unknown signal {name!r}{suggest(name, _SIGNALS)}")
