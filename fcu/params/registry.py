"""The parameter registry: definitions, validated values, change notification, persistence.

PX4 knows two parameter types on the wire, INT32 and REAL32; so do we. A REAL32
value is stored rounded to float32, so that what a client reads back is
bit-identical to what it wrote. Definitions are declared once, in the group
modules under ``fcu/params/defs/`` (one per PX4 parameter group), with
``define(...)``; ``ParamRegistry()`` collects all of them.

Precedence of values: definition default < airframe defaults (``set_defaults``)
< persisted user values (``load``) < run-time sets.
"""

from __future__ import annotations

import json
import math
import os
import struct
from dataclasses import dataclass
from typing import Callable, Iterable

from fcuemu.iolib.argtypes import InputError, suggest
from fcuemu.iolib.files import atomic_write

INT32 = "INT32"
REAL32 = "REAL32"
_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1
_F32 = struct.Struct("<f")


class ParamError(InputError):
    """A rejected lookup or set; the message says why in one line."""


class ParamSaveError(ParamError):
    """A set refused because the parameter file could not be written (a full disk): nothing changed."""


def to_float32(value: float) -> float:
    return _F32.unpack(_F32.pack(value))[0]


@dataclass(frozen=True, slots=True)
class ParamDef:
    name: str
    type: str
    default: float
    min: float
    max: float
    unit: str
    description: str
    group: str = ""
    values: tuple[tuple[int, str], ...] = ()  # enumerated INT32 meanings

    def check(self, value) -> int | float:
        """The value as stored, or ParamError saying why it is refused."""
        if isinstance(value, bool):
            value = int(value)
        if not isinstance(value, (int, float)):
            raise ParamError(f"{self.name}: expected a number, got {type(value).__name__}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ParamError(f"{self.name}: {value} is not a finite number")
        if self.type == INT32:
            if isinstance(value, float):
                if value != int(value):
                    raise ParamError(f"{self.name}: INT32 parameter, {value} is not an integer")
                value = int(value)
            if not (_INT32_MIN <= value <= _INT32_MAX):
                raise ParamError(f"{self.name}: {value} does not fit in INT32")
        else:
            value = to_float32(float(value))
        if value < self.min or value > self.max:
            raise ParamError(
                f"{self.name}: {value:g} out of range [{self.min:g}, {self.max:g}] {self.unit}".rstrip()
            )
        return value


_DEFINITIONS: dict[str, ParamDef] = {}


def define(name: str, type: str, default, min, max, unit: str, description: str,
           group: str = "", values: Iterable[tuple[int, str]] = ()) -> ParamDef:
    """Declare a parameter (at import time of a defs module)."""
    if len(name) > 16:
        raise ValueError(f"parameter name {name!r} longer than MAVLink's 16 characters")
    if type not in (INT32, REAL32):
        raise ValueError(f"{name}: type must be INT32 or REAL32")
    if name in _DEFINITIONS:
        raise ValueError(f"parameter {name} defined twice")
    d = ParamDef(name, type, default, min, max, unit, description, group or name.split("_")[0],
                 tuple(values))
    d.check(default)  # a definition's own default must be valid
    _DEFINITIONS[name] = d
    return d


def all_definitions() -> dict[str, ParamDef]:
    from . import defs  # noqa: F401  (imports every group module, which call define())

    return _DEFINITIONS


class ParamRegistry:
    """Current values of every defined parameter, in PX4's order (sorted by name)."""

    def __init__(self, definitions: dict[str, ParamDef] | None = None):
        defs = all_definitions() if definitions is None else definitions
        self.defs: dict[str, ParamDef] = {n: defs[n] for n in sorted(defs)}
        self._names = list(self.defs)
        self._index = {n: i for i, n in enumerate(self._names)}
        self._defaults = {n: d.check(d.default) for n, d in self.defs.items()}
        self._values = dict(self._defaults)
        self._listeners: list[Callable[[str, int | float], None]] = []
        self._path: str | None = None
        self.version = 0  # bumped on every change; cheap "did anything change" check for tasks

    # -- snapshots: the values, not the process's wiring (listeners, the bound file) nor the
    # definitions (code, the same in every process of this version) ------------------------------
    _WIRING = ("_listeners", "_path")
    _STATIC = ("defs", "_names", "_index")

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k not in self._WIRING + self._STATIC}

    def __setstate__(self, state: dict) -> None:
        live = {k: self.__dict__.get(k) for k in self._WIRING + self._STATIC}  # a live registry keeps its own
        if live["defs"] is None:  # a new object: the definitions of this version
            defs = all_definitions()
            live["defs"] = {n: defs[n] for n in sorted(state["_values"]) if n in defs}
            live["_names"] = list(live["defs"])
            live["_index"] = {n: i for i, n in enumerate(live["_names"])}
        self.__dict__.clear()
        self.__dict__.update(state)
        self.__dict__.update(live)
        self._listeners = live["_listeners"] or []

    # -- lookup -------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._names)

    def __contains__(self, name: str) -> bool:
        return name in self._values

    def __getitem__(self, name: str):
        return self._values[name]

    def get(self, name: str):
        try:
            return self._values[name]
        except KeyError:
            raise ParamError(f"unknown parameter {name!r}") from None

    def index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise ParamError(f"unknown parameter {name!r}") from None

    def name_at(self, index: int) -> str:
        if not 0 <= index < len(self._names):
            raise ParamError(f"parameter index {index} out of range 0..{len(self._names) - 1}")
        return self._names[index]

    def names(self) -> list[str]:
        return list(self._names)

    def default(self, name: str):
        return self._defaults[name]

    def changed(self) -> dict[str, int | float]:
        """Values that differ from the (airframe) defaults: what persistence stores."""
        return {n: v for n, v in self._values.items() if v != self._defaults[n]}

    # -- changes ------------------------------------------------------------
    def subscribe(self, callback: Callable[[str, int | float], None]) -> None:
        self._listeners.append(callback)

    def set(self, name: str, value) -> int | float:
        """Validate and store; returns the stored value. Raises ParamError, leaving the old value."""
        d = self.defs.get(name)
        if d is None:
            raise ParamError(f"unknown parameter {name!r}")
        stored = d.check(value)
        if stored != self._values[name] or type(stored) is not type(self._values[name]):
            if self._path is not None:  # stored first: a value is never set that the file does not hold
                self._save(self._path, {**self._values, name: stored}, name)
            self._values[name] = stored
            self.version += 1
            for cb in self._listeners:
                cb(name, stored)
        return stored

    def set_many(self, values: dict) -> dict:
        """Validate every value first, then store them all and save once (e.g. a calibration's results)."""
        checked = {}
        for name, value in values.items():
            d = self.defs.get(name)
            if d is None:
                raise ParamError(f"unknown parameter {name!r}")
            checked[name] = d.check(value)
        path, self._path = self._path, None
        try:
            for name, value in checked.items():
                self.set(name, value)
        finally:
            self._path = path
        if path is not None:
            self.save(path)
        return checked

    def set_defaults(self, values: dict) -> None:
        """Airframe defaults: replace defaults (and current values still at the old default)."""
        for name, value in values.items():
            d = self.defs.get(name)
            if d is None:
                raise ParamError(f"airframe default for unknown parameter {name!r}")
            stored = d.check(value)
            if self._values[name] == self._defaults[name]:
                self._values[name] = stored
            self._defaults[name] = stored
        self.version += 1

    def reset(self, name: str | None = None) -> None:
        for n in [name] if name else self._names:
            self.set(n, self._defaults[n])

    # -- persistence --------------------------------------------------------
    def bind_file(self, path: str) -> list[str]:
        """Load values from `path` (if it exists) and save there atomically after every change.

        Returns one warning per entry that could not be applied (unknown name, out of
        range): such entries are reported and dropped, never silently kept.
        """
        warnings = []
        if os.path.exists(path):
            warnings = self.load(path)
        self._path = path
        self.save(path)
        return warnings

    def load(self, path: str) -> list[str]:
        """Apply a parameter file; every entry is checked first (files.py), and a file with a problem
        (an unknown name, a value out of range, not JSON) raises ParamError with nothing applied."""
        values = read_param_file(path, self.defs)
        saved_path, self._path = self._path, None
        try:
            for name, value in values.items():
                self.set(name, value)
        finally:
            self._path = saved_path
        return []

    def save(self, path: str) -> None:
        """Write the non-default values atomically: a kill never leaves a torn file."""
        self._save(path, self._values)

    def _save(self, path: str, values: dict, name: str | None = None) -> None:
        changed = {n: v for n, v in values.items() if v != self._defaults[n]}
        try:
            atomic_write(path, json.dumps({"format": "fcuemu-params-1", "params": changed}, indent=1, sort_keys=True))
        except OSError as e:
            what = f"{name}: not set: " if name else ""
            raise ParamSaveError(f"{what}cannot write the parameter file {path}: {e.strerror or e}") from None


# -- parameter files, read strictly ----------------------------------------------------------------
# A file is a JSON object, either fcuemu's own {"format": "fcuemu-params-1", "params": {NAME: value}}
# or a plain {NAME: value}: the persisted --params file, --defaults, tuned parameter files. Every
# name must be defined, every value a number of its type inside its range; the first problem is a
# ParamError naming the file, the parameter and what is allowed, and nothing of the file is applied.
FORMAT = "fcuemu-params-1"


def read_param_file(path: str, defs: dict, what: str = "parameter file") -> dict:
    """{name: stored value} of a parameter file, every entry checked against `defs` (name -> ParamDef)."""
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except IsADirectoryError:
        raise ParamError(f"{what} {path}: a directory, not a JSON file") from None
    except OSError as e:
        raise ParamError(f"cannot read {what} {path}: {e.strerror or e}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ParamError(f"{what} {path}: not valid JSON: {e}") from None
    return check_param_values(data, path, defs, what)


def check_param_values(data, path: str, defs: dict, what: str = "parameter file") -> dict:
    if not isinstance(data, dict):
        raise ParamError(f"{what} {path}: expected a JSON object ({{\"format\": \"{FORMAT}\", \"params\": "
                         f"{{NAME: value}}}} or {{NAME: value}}), got {type(data).__name__}")
    if "params" in data or "format" in data:
        extra = sorted(set(data) - {"format", "params"})
        if extra:
            raise ParamError(f"{what} {path}: {extra[0]}: unknown key (allowed: format, params)")
        if data.get("format", FORMAT) != FORMAT:
            raise ParamError(f"{what} {path}: format: {data['format']!r} is not {FORMAT!r}")
        values = data.get("params", {})
        prefix = "params."
        if not isinstance(values, dict):
            raise ParamError(f"{what} {path}: params: must be an object of NAME: value")
    else:
        values, prefix = data, ""
    out = {}
    for name, value in values.items():
        d = defs.get(name)
        if d is None:
            raise ParamError(f"{what} {path}: {prefix}{name}: unknown parameter{suggest(name, defs)}")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError(f"{what} {path}: {prefix}{name}: must be a number (got {value!r})")
        try:
            out[name] = d.check(value)
        except ParamError as e:
            raise ParamError(f"{what} {path}: {prefix}{name}: {str(e).removeprefix(name + ': ')}") from None
    return out
