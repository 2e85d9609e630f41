"""Parameter values on the wire and in files. Pure.

Wire: PARAM_VALUE / PARAM_SET carry every value in a float field. PX4 (capability
MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE) copies an integer's bytes into that
field; ArduPilot (PARAM_ENCODE_C_CAST) converts the number. We decode from the
payload's own 4 bytes, so no integer is bent by a float conversion on the way.

Files:
- QGroundControl `.params`: ``# comments`` then ``SYSID COMPID NAME VALUE TYPE`` per line
  (tab-separated; TYPE is MAV_PARAM_TYPE, 6 = INT32, 9 = REAL32). What `param save` writes.
- MAVProxy / Mission Planner: ``NAME VALUE`` (space or comma separated).
- JSON: ``{"NAME": value, ...}`` or fcuemu's ``{"format": "fcuemu-params-1", "params": {...}}``.
"""

from __future__ import annotations

import fnmatch
import json
import math
import struct
from dataclasses import dataclass

MAV_PARAM_TYPE_UINT8, MAV_PARAM_TYPE_INT8, MAV_PARAM_TYPE_UINT16, MAV_PARAM_TYPE_INT16 = 1, 2, 3, 4
MAV_PARAM_TYPE_UINT32, MAV_PARAM_TYPE_INT32, MAV_PARAM_TYPE_UINT64, MAV_PARAM_TYPE_INT64 = 5, 6, 7, 8
MAV_PARAM_TYPE_REAL32, MAV_PARAM_TYPE_REAL64 = 9, 10
TYPE_NAMES = {1: "UINT8", 2: "INT8", 3: "UINT16", 4: "INT16", 5: "UINT32", 6: "INT32", 7: "UINT64", 8: "INT64",
              9: "REAL32", 10: "REAL64"}
_INT_FORMATS = {1: "<B", 2: "<b", 3: "<H", 4: "<h", 5: "<I", 6: "<i"}
_F32 = struct.Struct("<f")


class ParamFileError(ValueError):
    pass


def is_int_type(ptype: int) -> bool:
    return ptype in _INT_FORMATS or ptype in (7, 8)


def to_float32(v: float) -> float:
    return _F32.unpack(_F32.pack(v))[0]


def decode_bytes(raw4: bytes, ptype: int, bytewise: bool = True):
    """The value of a PARAM_VALUE whose float field holds these 4 bytes."""
    raw4 = bytes(raw4[:4]).ljust(4, b"\x00")
    if ptype in _INT_FORMATS:
        if bytewise:
            fmt = _INT_FORMATS[ptype]
            size = struct.calcsize(fmt)
            return struct.unpack(fmt, raw4[:size])[0]
        return int(round(_F32.unpack(raw4)[0]))
    return _F32.unpack(raw4)[0]


def encode_bytes(value, ptype: int, bytewise: bool = True) -> bytes:
    """The 4 bytes of the float field of a PARAM_SET for `value`."""
    if ptype in _INT_FORMATS:
        iv = int(value)
        if bytewise:
            fmt = _INT_FORMATS[ptype]
            try:
                return struct.pack(fmt, iv).ljust(4, b"\x00")
            except struct.error:
                raise ValueError(f"{value} does not fit in {TYPE_NAMES[ptype]}") from None
        return _F32.pack(float(iv))
    return _F32.pack(float(value))


def coerce(text_or_value, ptype: int):
    """A user's value (text or number) as the parameter's type; ValueError if it is not one."""
    v = text_or_value
    if isinstance(v, str):
        s = v.strip()
        if is_int_type(ptype):
            try:
                f = float(s)
            except ValueError:
                raise ValueError(f"{v!r} is not a number") from None
            if not math.isfinite(f) or f != int(f):
                raise ValueError(f"{v!r} is not an integer (the parameter is {TYPE_NAMES.get(ptype, ptype)})")
            return int(f)
        try:
            return float(s)
        except ValueError:
            raise ValueError(f"{v!r} is not a number") from None
    if is_int_type(ptype):
        if isinstance(v, float) and v != int(v):
            raise ValueError(f"{v} is not an integer (the parameter is {TYPE_NAMES.get(ptype, ptype)})")
        return int(v)
    return float(v)


def same_value(a, b, ptype: int) -> bool:
    if is_int_type(ptype):
        return int(a) == int(b)
    fa, fb = to_float32(float(a)), to_float32(float(b))
    return fa == fb or (fa != fa and fb != fb)


def format_value(v, ptype: int) -> str:
    if is_int_type(ptype):
        return str(int(v))
    f = float(v)
    if f != f:
        return "nan"
    # the shortest text that reads back as the same float32
    for digits in range(6, 10):
        s = f"{f:.{digits}g}"
        if to_float32(float(s)) == to_float32(f):
            return s
    return repr(f)


@dataclass(frozen=True)
class ParamEntry:
    name: str
    value: int | float
    ptype: int | None  # None: the file did not say


def write_qgc(entries, sysid: int = 1, compid: int = 1, header: str = "") -> str:
    lines = [f"# Onboard parameters for Vehicle {sysid}", "#"]
    if header:
        lines += [f"# {h}" for h in header.splitlines()] + ["#"]
    lines.append("# Vehicle-Id Component-Id Name Value Type")
    for e in sorted(entries, key=lambda e: e.name):
        ptype = e.ptype
        if ptype is None:
            ptype = MAV_PARAM_TYPE_INT32 if isinstance(e.value, int) else MAV_PARAM_TYPE_REAL32
        lines.append(f"{sysid}\t{compid}\t{e.name}\t{format_value(e.value, ptype)}\t{ptype}")
    return "\n".join(lines) + "\n"


def _number(tok: str, where: str):
    try:
        f = float(tok)
    except ValueError:
        raise ParamFileError(f"{where}: {tok!r} is not a number") from None
    if tok.strip().lstrip("+-").isdigit():
        return int(tok)
    return f


def parse(text: str, path: str = "<params>") -> list[ParamEntry]:
    s = text.lstrip()
    if s.startswith("{"):
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as e:
            raise ParamFileError(f"{path}: not valid JSON ({e.msg})") from None
        values = doc.get("params", doc) if isinstance(doc, dict) else None
        if not isinstance(values, dict):
            raise ParamFileError(f"{path}: expected a JSON object of NAME -> value")
        out = []
        for k, v in values.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                continue  # e.g. "format": "fcuemu-params-1"
            out.append(ParamEntry(k, v, None))
        return out
    out = []
    for n, line in enumerate(text.splitlines(), start=1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        tok = line.replace(",", " ").split()
        where = f"{path}:{n}"
        if len(tok) == 5:  # QGroundControl
            name, value, ptype = tok[2], tok[3], tok[4]
            try:
                pt = int(ptype)
            except ValueError:
                raise ParamFileError(f"{where}: type {ptype!r} is not a MAV_PARAM_TYPE number") from None
            try:
                v = coerce(value, pt)
            except ValueError as e:
                raise ParamFileError(f"{where}: {name}: {e}") from None
            out.append(ParamEntry(name, v, pt))
        elif len(tok) == 2:  # MAVProxy
            out.append(ParamEntry(tok[0], _number(tok[1], where), None))
        else:
            raise ParamFileError(f"{where}: expected 'SYSID COMPID NAME VALUE TYPE' or 'NAME VALUE'")
    return out


def load(path: str) -> list[ParamEntry]:
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise ParamFileError(f"cannot read {path}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise ParamFileError(f"{path}: not a text file (a parameter file is QGC .params, NAME VALUE lines "
                             "or JSON)") from None
    return parse(text, path)


def matches(name: str, pattern: str | None) -> bool:
    """Shell-style, case-insensitive; a pattern without wildcards matches as a prefix (MPC matches MPC_*)."""
    if not pattern:
        return True
    p = pattern.upper()
    if not any(c in p for c in "*?["):
        return name.upper().startswith(p)
    return fnmatch.fnmatchcase(name.upper(), p)


def diff(vehicle: dict, entries) -> list[dict]:
    """Differences between the vehicle's values {name: (value, ptype)} and a file's entries."""
    out = []
    for e in entries:
        cur = vehicle.get(e.name)
        if cur is None:
            out.append({"name": e.name, "vehicle": None, "file": e.value, "note": "not on the vehicle"})
            continue
        value, ptype = cur
        try:
            fv = coerce(e.value, ptype)
        except ValueError:
            out.append({"name": e.name, "vehicle": value, "file": e.value, "note": "type mismatch"})
            continue
        if not same_value(value, fv, ptype):
            out.append({"name": e.name, "vehicle": value, "file": fv})
    return out
