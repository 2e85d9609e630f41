"""Airframes: the vehicle's physical numbers, loaded from a TOML file (`sim/airframes/*.toml`).

An airframe file gives each number either bare (`mass_kg = 0.5`) or with its source
(`mass_kg = { value = 0.5, source = "seed 001 simulate.m" }`); the stock files always give
the source (a test checks it). Units are SI unless the key says otherwise.

Rotors are stored in PX4 motor order and must match PX4's geometry for the frame:
  quad X ("x"): 1 front-right CCW (+,+), 2 rear-left CCW (-,-), 3 front-left CW (+,-), 4 rear-right CW (-,+)
  quad + ("+"): 1 right CCW (0,+), 2 left CCW (0,-), 3 front CW (+,0), 4 rear CW (-,0)
positions (x_m, y_m) in body FRD; spin +1 = counter-clockwise seen from above (PX4 KM > 0).
A seed's own rotor number is kept as `seed_number` (documentation only).

A bad file raises `AirframeError` (a ValueError) whose message names the file and the field.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

from fcuemu.iolib.argtypes import InputError, suggest

from .motors import DcMotorParams

AIRFRAME_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "airframes")

# PX4 motor order: (sign of x, sign of y, spin) per motor, for each frame.
PX4_LAYOUT = {
    "x": ((1, 1, 1), (-1, -1, 1), (1, -1, -1), (-1, 1, -1)),
    "+": ((0, 1, 1), (0, -1, 1), (1, 0, -1), (-1, 0, -1)),
}
_PLACE = {1: "front", -1: "rear", 0: ""}
_SIDE = {1: "right", -1: "left", 0: ""}


MOTOR_MODELS = ("lag", "dc", "ideal")  # sim/motors.py


class AirframeError(InputError):
    """A missing, unknown or invalid airframe (the message names the file and the field)."""


def with_motor_model(af: "Airframe", model: str | None) -> "Airframe":
    """The airframe with another motor model ("lag", "dc", "ideal"; None keeps its own)."""
    if model is None or model == af.motor_model:
        return af
    if model not in MOTOR_MODELS:
        raise AirframeError(f"motor model {model!r}: one of {', '.join(MOTOR_MODELS)}")
    if model == "dc" and af.dc_motor is None:
        raise AirframeError(f"airframe {af.name} has no [motors.dc] constants for the dc motor model (seed001 has them)")
    return dataclasses.replace(af, motor_model=model)


@dataclass(frozen=True)
class Rotor:
    """One rotor: position in body FRD (m), spin (+1 CCW from above), thrust/torque coefficients."""
    x_m: float
    y_m: float
    z_m: float
    spin: int
    kt_n_per_rad2_s2: float
    kq_nm_per_rad2_s2: float
    seed_number: int | None = None


@dataclass(frozen=True)
class Effects:
    """Physical effects that can be switched off in the file."""
    drag: bool = True
    quadratic_drag: bool = False
    gyroscopic: bool = True
    motor_lag: bool = True
    ground: bool = True


@dataclass(frozen=True)
class BatteryParams:
    """LiPo pack. r_internal_ohm is the whole pack's resistance; efficiency = shaft power / electrical power."""
    cells: int = 3
    capacity_mah: float = 1500.0
    cell_v_full: float = 4.2
    cell_v_empty: float = 3.3
    r_internal_ohm: float = 0.04
    efficiency: float = 0.75
    avionics_current_a: float = 0.3


@dataclass(frozen=True)
class SensorNoise:
    """A 3-axis or scalar sensor. Units: accel m/s^2, gyro rad/s, mag gauss, baro Pa.

    noise_std: white noise per sample; bias_std: std of the constant bias drawn once per run;
    random_walk: bias random-walk density (unit / sqrt(s)); rate_hz: sample rate (the IMU samples
    on every `sample_sensors()` call; its rate_hz is informational).
    """
    rate_hz: float
    noise_std: float
    bias_std: float = 0.0
    random_walk: float = 0.0


@dataclass(frozen=True)
class GpsNoise:
    """GPS receiver: white noise per fix, constant bias per run, reported accuracies, satellites."""
    rate_hz: float = 10.0
    noise_std_h_m: float = 0.05
    noise_std_v_m: float = 0.1
    noise_std_vel_m_s: float = 0.05
    bias_std_h_m: float = 0.3
    bias_std_v_m: float = 0.5
    eph_m: float = 0.6
    epv_m: float = 0.9
    satellites: int = 12


@dataclass(frozen=True)
class Sensors:
    accel: SensorNoise = SensorNoise(250.0, 0.05, 0.02, 0.001)
    gyro: SensorNoise = SensorNoise(250.0, 0.005, 0.002, 0.0001)
    mag: SensorNoise = SensorNoise(100.0, 0.002, 0.005, 0.0)
    baro: SensorNoise = SensorNoise(50.0, 1.5, 10.0, 0.2)
    gps: GpsNoise = GpsNoise()


@dataclass(frozen=True)
class Airframe:
    name: str
    frame: str
    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    rotors: tuple[Rotor, ...]
    rotor_inertia_kg_m2: float
    omega_min_rad_s: float
    omega_max_rad_s: float
    motor_tau_s: float
    drag_linear_kg_s: tuple[float, float, float]
    drag_quadratic_kg_m: tuple[float, float, float]
    effects: Effects = Effects()
    battery: BatteryParams = BatteryParams()
    sensors: Sensors = Sensors()
    sources: Mapping[str, str] = field(default_factory=dict, compare=False)
    description: str = ""
    path: str = ""
    motor_model: str = "lag"                 # "lag" (first order, motor_tau_s), "dc" or "ideal" (sim.motors)
    dc_motor: DcMotorParams | None = None    # [motors.dc], required by model = "dc"

    @property
    def arm_radius_m(self) -> float:
        """The farthest rotor's distance from the centre of gravity: the vehicle's radius in a collision."""
        return max(math.hypot(r.x_m, r.y_m) for r in self.rotors)

    def hover_omega_rad_s(self, gravity_m_s2: float = 9.80665) -> float:
        """Equal rotor speed whose total thrust carries the weight (rad/s)."""
        return math.sqrt(self.mass_kg * gravity_m_s2 / sum(r.kt_n_per_rad2_s2 for r in self.rotors))

    def thrust_to_weight(self, gravity_m_s2: float = 9.80665) -> float:
        """Total thrust at omega_max over weight."""
        kt = sum(r.kt_n_per_rad2_s2 for r in self.rotors)
        return kt * self.omega_max_rad_s ** 2 / (self.mass_kg * gravity_m_s2)


def list_airframes() -> list[str]:
    """Names of the stock airframes (files in sim/airframes/)."""
    return sorted(f[:-5] for f in os.listdir(AIRFRAME_DIR) if f.endswith(".toml"))


def load_airframe(name_or_path: str | os.PathLike) -> Airframe:
    """A stock airframe by name (`"luukkonen"`) or a user's airframe file by path."""
    text = os.fspath(name_or_path)
    if os.path.isfile(text):
        path = text
    elif text in list_airframes():
        path = os.path.join(AIRFRAME_DIR, text + ".toml")
    elif text.endswith(".toml") or os.sep in text:
        raise AirframeError(f"cannot read airframe file {text}: no such file")
    else:
        raise AirframeError(f"unknown airframe {text!r}{suggest(text, list_airframes())}: stock airframes are "
                            f"{', '.join(list_airframes())}; "
                            "or give the path of a .toml file")
    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except OSError as e:
        raise AirframeError(f"cannot read airframe file {path}: {e.strerror or e}") from None
    except tomllib.TOMLDecodeError as e:
        raise AirframeError(f"airframe file {path}: not valid TOML: {e}") from None
    return parse_airframe(raw, path)


def parse_airframe(raw: dict, path: str = "<airframe>") -> Airframe:
    """Build and validate an Airframe from a decoded TOML document."""
    return _Parser(path).airframe(raw)


_MISSING = object()


class _Parser:
    def __init__(self, path: str):
        self.path = path
        self.sources: dict[str, str] = {}

    def fail(self, where: str, msg: str):
        raise AirframeError(f"airframe file {self.path}: {where}: {msg}")

    def table(self, doc: dict, key: str, allowed: set[str], required: bool = False, prefix: str = "") -> dict:
        t = doc.get(key, _MISSING)
        where = prefix + key
        if t is _MISSING:
            if required:
                self.fail(where, "missing required table")
            return {}
        if not isinstance(t, dict):
            self.fail(where, "must be a table")
        self.no_unknown(t, allowed, where + ".")
        return t

    def no_unknown(self, t: dict, allowed: set[str], prefix: str) -> None:
        for k in t:
            if k not in allowed:
                hint = suggest(k, allowed).strip()
                self.fail(prefix + k, f"unknown field (allowed: {', '.join(sorted(allowed))}"
                                      f"{'; ' + hint[1:-1] if hint else ''})")

    def get(self, t: dict, key: str, where: str, kind: str, default=_MISSING):
        """Value of t[key] (bare or {value, source}), checked against `kind`; records its source."""
        v = t.get(key, _MISSING)
        if v is _MISSING:
            if default is _MISSING:
                self.fail(where, "missing required field")
            return default
        if isinstance(v, dict):
            extra = set(v) - {"value", "source"}
            if extra or "value" not in v:
                self.fail(where, "must be a value or a table { value = ..., source = \"...\" }")
            src = v.get("source", "")
            if not isinstance(src, str):
                self.fail(where + ".source", "must be a string")
            self.sources[where] = src
            v = v["value"]
        return self.check(v, where, kind)

    def check(self, v, where: str, kind: str):
        def num(x) -> bool:
            return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)

        if kind == "bool":
            if not isinstance(v, bool):
                self.fail(where, f"must be true or false (got {v!r})")
            return v
        if kind == "str":
            if not isinstance(v, str):
                self.fail(where, f"must be a string (got {v!r})")
            return v
        if kind.startswith("vec3"):
            if not (isinstance(v, list) and len(v) == 3 and all(num(x) for x in v)):
                self.fail(where, f"must be a list of 3 numbers (got {v!r})")
            sub = kind[4:] or "float"
            return tuple(self.check(float(x), where, sub) for x in v)
        if kind == "int+":
            if not (isinstance(v, int) and not isinstance(v, bool) and v > 0):
                self.fail(where, f"must be a positive integer (got {v!r})")
            return v
        if kind == "spin":
            if v not in (1, -1) or isinstance(v, bool):
                self.fail(where, f"must be 1 (CCW seen from above) or -1 (CW) (got {v!r})")
            return int(v)
        if not num(v):
            self.fail(where, f"must be a finite number (got {v!r})")
        v = float(v)
        if kind == "pos" and not v > 0:
            self.fail(where, f"must be positive (got {v!r})")
        if kind == "nonneg" and v < 0:
            self.fail(where, f"must not be negative (got {v!r})")
        if kind == "frac" and not 0 < v <= 1:
            self.fail(where, f"must be in (0, 1] (got {v!r})")
        return v

    def airframe(self, doc: dict) -> Airframe:
        top = {"name", "description", "frame", "body", "motors", "rotor_defaults", "rotors", "drag",
               "effects", "battery", "sensors"}
        self.no_unknown(doc, top, "")
        default_name = os.path.splitext(os.path.basename(self.path))[0]
        name = self.get(doc, "name", "name", "str", default_name)
        description = self.get(doc, "description", "description", "str", "")
        frame = self.get(doc, "frame", "frame", "str")
        if frame not in PX4_LAYOUT:
            self.fail("frame", f'must be "x" or "+" (got {frame!r})')
        body = self.table(doc, "body", {"mass_kg", "inertia_kg_m2"}, required=True)
        mass = self.get(body, "mass_kg", "body.mass_kg", "pos")
        inertia = self.get(body, "inertia_kg_m2", "body.inertia_kg_m2", "vec3pos")
        mot = self.table(doc, "motors", {"omega_min_rad_s", "omega_max_rad_s", "motor_tau_s",
                                         "rotor_inertia_kg_m2", "model", "dc"}, required=True)
        w_max = self.get(mot, "omega_max_rad_s", "motors.omega_max_rad_s", "pos")
        w_min = self.get(mot, "omega_min_rad_s", "motors.omega_min_rad_s", "nonneg", 0.0)
        if w_min >= w_max:
            self.fail("motors.omega_min_rad_s", f"must be below omega_max_rad_s ({w_max})")
        tau = self.get(mot, "motor_tau_s", "motors.motor_tau_s", "pos", 0.02)
        j_r = self.get(mot, "rotor_inertia_kg_m2", "motors.rotor_inertia_kg_m2", "nonneg", 0.0)
        motor_model, dc_motor = self.motor_model(mot, j_r)
        rotors = self.rotors(doc, frame)
        drag = self.table(doc, "drag", {"linear_kg_s", "quadratic_kg_m"})
        lin = self.get(drag, "linear_kg_s", "drag.linear_kg_s", "vec3nonneg", (0.0, 0.0, 0.0))
        quad = self.get(drag, "quadratic_kg_m", "drag.quadratic_kg_m", "vec3nonneg", (0.0, 0.0, 0.0))
        eff = self.table(doc, "effects", {"drag", "quadratic_drag", "gyroscopic", "motor_lag", "ground"})
        effects = Effects(**{k: self.get(eff, k, "effects." + k, "bool", getattr(Effects(), k))
                             for k in ("drag", "quadratic_drag", "gyroscopic", "motor_lag", "ground")})
        return Airframe(name=name, frame=frame, mass_kg=mass, inertia_kg_m2=inertia, rotors=rotors,
                        rotor_inertia_kg_m2=j_r, omega_min_rad_s=w_min, omega_max_rad_s=w_max,
                        motor_tau_s=tau, drag_linear_kg_s=lin, drag_quadratic_kg_m=quad, effects=effects,
                        battery=self.battery(doc), sensors=self.sensors(doc),
                        sources=MappingProxyType(dict(self.sources)), description=description,
                        path=os.path.abspath(self.path) if os.path.exists(self.path) else self.path,
                        motor_model=motor_model, dc_motor=dc_motor)

    def motor_model(self, mot: dict, j_r: float) -> tuple[str, DcMotorParams | None]:
        """[motors] model ("lag" default, or "dc") and the [motors.dc] armature constants."""
        model = self.get(mot, "model", "motors.model", "str", "lag")
        if model not in MOTOR_MODELS:
            self.fail("motors.model", f'must be "lag", "dc" or "ideal" (got {model!r})')
        kinds = {"resistance_ohm": "pos", "inductance_h": "pos", "ke_v_s_per_rad": "pos",
                 "kt_nm_per_a": "pos", "friction_nm_s_per_rad": "nonneg"}
        if "dc" not in mot:
            if model == "dc":
                self.fail("motors.dc", 'model = "dc" needs a [motors.dc] table (' + ", ".join(kinds) + ")")
            return model, None
        t = self.table(mot, "dc", set(kinds), prefix="motors.")
        pre = "motors.dc."
        ke = self.get(t, "ke_v_s_per_rad", pre + "ke_v_s_per_rad", "pos")
        dc = DcMotorParams(self.get(t, "resistance_ohm", pre + "resistance_ohm", "pos"),
                           self.get(t, "inductance_h", pre + "inductance_h", "pos"), ke,
                           self.get(t, "kt_nm_per_a", pre + "kt_nm_per_a", "pos", ke),  # SI: Kt = Ke
                           self.get(t, "friction_nm_s_per_rad", pre + "friction_nm_s_per_rad", "nonneg", 0.0))
        if model == "dc" and not j_r > 0:
            self.fail("motors.rotor_inertia_kg_m2", 'model = "dc" needs the rotor + prop inertia (> 0)')
        return model, dc

    def rotors(self, doc: dict, frame: str) -> tuple[Rotor, ...]:
        keys = {"kt_n_per_rad2_s2", "kq_nm_per_rad2_s2", "z_m"}
        dflt = self.table(doc, "rotor_defaults", keys)
        d_kt = self.get(dflt, "kt_n_per_rad2_s2", "rotor_defaults.kt_n_per_rad2_s2", "pos", None)
        d_kq = self.get(dflt, "kq_nm_per_rad2_s2", "rotor_defaults.kq_nm_per_rad2_s2", "nonneg", None)
        d_z = self.get(dflt, "z_m", "rotor_defaults.z_m", "float", 0.0)
        lst = doc.get("rotors", _MISSING)
        if lst is _MISSING:
            self.fail("rotors", "missing required [[rotors]] list (4 rotors in PX4 motor order)")
        if not (isinstance(lst, list) and len(lst) == 4 and all(isinstance(r, dict) for r in lst)):
            self.fail("rotors", "must be 4 [[rotors]] tables in PX4 motor order")
        out = []
        for i, r in enumerate(lst, start=1):
            w = f"rotors[{i}]"
            self.no_unknown(r, keys | {"x_m", "y_m", "spin", "seed_number"}, w + ".")
            kt = self.get(r, "kt_n_per_rad2_s2", w + ".kt_n_per_rad2_s2", "pos", d_kt)
            kq = self.get(r, "kq_nm_per_rad2_s2", w + ".kq_nm_per_rad2_s2", "nonneg", d_kq)
            if kt is None:
                self.fail(w + ".kt_n_per_rad2_s2", "missing (and no rotor_defaults.kt_n_per_rad2_s2)")
            if kq is None:
                self.fail(w + ".kq_nm_per_rad2_s2", "missing (and no rotor_defaults.kq_nm_per_rad2_s2)")
            x = self.get(r, "x_m", w + ".x_m", "float")
            y = self.get(r, "y_m", w + ".y_m", "float")
            z = self.get(r, "z_m", w + ".z_m", "float", d_z)
            spin = self.get(r, "spin", w + ".spin", "spin")
            seed_no = self.get(r, "seed_number", w + ".seed_number", "int+", None)
            sx, sy, sspin = PX4_LAYOUT[frame][i - 1]
            tol = 1e-9 * max(1.0, abs(x), abs(y))
            ok = all((s == 0 and abs(v) <= tol) or (s != 0 and v * s > tol) for s, v in ((sx, x), (sy, y)))
            if not ok or spin != sspin:
                where = " ".join(p for p in (_PLACE[sx], _SIDE[sy]) if p)
                self.fail(w, f"PX4 quad {frame} motor {i} is {where} "
                             f"(x {'>' if sx > 0 else '<' if sx < 0 else '='} 0, "
                             f"y {'>' if sy > 0 else '<' if sy < 0 else '='} 0) spinning "
                             f"{'CCW (spin = 1)' if sspin > 0 else 'CW (spin = -1)'}; got x_m={x}, y_m={y}, "
                             f"spin={spin}")
            out.append(Rotor(x, y, z, spin, kt, kq, seed_no))
        return tuple(out)

    def battery(self, doc: dict) -> BatteryParams:
        d = BatteryParams()
        kinds = {"cells": "int+", "capacity_mah": "pos", "cell_v_full": "pos", "cell_v_empty": "pos",
                 "r_internal_ohm": "nonneg", "efficiency": "frac", "avionics_current_a": "nonneg"}
        t = self.table(doc, "battery", set(kinds))
        vals = {k: self.get(t, k, "battery." + k, kind, getattr(d, k)) for k, kind in kinds.items()}
        if vals["cell_v_empty"] >= vals["cell_v_full"]:
            self.fail("battery.cell_v_empty", f"must be below cell_v_full ({vals['cell_v_full']})")
        return BatteryParams(**vals)

    def sensors(self, doc: dict) -> Sensors:
        d = Sensors()
        t = self.table(doc, "sensors", {"accel", "gyro", "mag", "baro", "gps"})
        out = {}
        for name in ("accel", "gyro", "mag", "baro"):
            dn = getattr(d, name)
            kinds = {"rate_hz": "pos", "noise_std": "nonneg", "bias_std": "nonneg", "random_walk": "nonneg"}
            s = self.table(t, name, set(kinds), prefix="sensors.")
            pre = f"sensors.{name}."
            out[name] = SensorNoise(**{k: self.get(s, k, pre + k, kind, getattr(dn, k)) for k, kind in kinds.items()})
        dg = d.gps
        kinds = {k: ("int+" if k == "satellites" else "pos" if k == "rate_hz" else "nonneg")
                 for k in GpsNoise.__dataclass_fields__}
        g = self.table(t, "gps", set(kinds), prefix="sensors.")
        out["gps"] = GpsNoise(**{k: self.get(g, k, "sensors.gps." + k, kind, getattr(dg, k))
                                 for k, kind in kinds.items()})
        return Sensors(**out)
