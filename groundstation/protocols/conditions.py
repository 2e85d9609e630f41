"""Conditions for `gcs wait`: `mode=AUTO.LOITER`, `alt>9.5`, `landed`, `!armed`, `battery<=30`. Pure.

A condition is ``NAME OP VALUE`` or a bare boolean ``NAME`` (``!NAME`` / ``not NAME``
negates it). OP is one of ``= == != < <= > >=``. Names are keys of the vehicle
snapshot (`state.VehicleState.snapshot()`), plus a few friendly aliases. Text values
(mode, landed_state, mission_state) compare case-insensitively; flight modes also
accept aliases (``mode=HOLD`` is ``mode=AUTO.LOITER``). A value the vehicle has not
reported yet makes the condition false (not an error), so `wait` keeps waiting.
"""

from __future__ import annotations

import operator
import re
from dataclasses import dataclass

from . import modes

OPS = {
    "=": operator.eq, "==": operator.eq, "!=": operator.ne,
    "<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
}

# Snapshot keys usable in conditions, with their kind and a word of help.
VARIABLES = {
    "mode": ("text", "flight mode (PX4 name or alias)"),
    "armed": ("bool", "motors armed"),
    "disarmed": ("bool", "motors disarmed"),
    "landed": ("bool", "on the ground (EXTENDED_SYS_STATE)"),
    "in_air": ("bool", "flying (in air, taking off or landing)"),
    "landed_state": ("text", "ON_GROUND, IN_AIR, TAKEOFF, LANDING"),
    "prearm_ok": ("bool", "arming checks pass (SYS_STATUS PREARM_CHECK)"),
    "alt": ("number", "altitude above home, m"),
    "alt_amsl": ("number", "altitude above mean sea level, m"),
    "lat": ("number", "latitude, deg"),
    "lon": ("number", "longitude, deg"),
    "groundspeed": ("number", "horizontal speed, m/s"),
    "climb": ("number", "climb rate (up positive), m/s"),
    "heading": ("number", "heading, deg"),
    "roll": ("number", "roll, deg"),
    "pitch": ("number", "pitch, deg"),
    "yaw": ("number", "yaw, deg"),
    "home_dist": ("number", "horizontal distance from home, m"),
    "battery_pct": ("number", "battery remaining, %"),
    "voltage": ("number", "battery voltage, V"),
    "gps_fix": ("number", "GPS fix type (3 = 3D)"),
    "sats": ("number", "satellites visible"),
    "mission_seq": ("number", "current mission item"),
    "mission_total": ("number", "mission items on the vehicle"),
    "mission_state": ("text", "NO_MISSION, NOT_STARTED, ACTIVE, PAUSED, COMPLETE"),
    "mission_done": ("bool", "mission finished (MISSION_CURRENT.mission_state = COMPLETE)"),
    "throttle": ("number", "throttle, %"),
}
ALIASES = {
    "altitude": "alt", "rel_alt": "alt", "relative_alt": "alt", "amsl": "alt_amsl",
    "speed": "groundspeed", "battery": "battery_pct", "fix": "gps_fix", "satellites": "sats",
    "seq": "mission_seq", "flying": "in_air", "armable": "prearm_ok", "mode_name": "mode",
}

_RE = re.compile(r"^\s*(?P<neg>!|not\s+)?(?P<name>[A-Za-z_][A-Za-z0-9_.]*)\s*"
                 r"(?:(?P<op>==|!=|<=|>=|=|<|>)\s*(?P<value>\S.*?))?\s*$")


class ConditionError(ValueError):
    pass


@dataclass(frozen=True)
class Condition:
    name: str
    op: str | None
    value: object
    negate: bool = False
    text: str = ""

    def evaluate(self, snap: dict) -> bool:
        """True when the condition holds for this snapshot (False when the value is unknown)."""
        v = snap.get(self.name)
        if v is None:
            return False
        if self.op is None:
            return bool(v) != self.negate
        kind = VARIABLES[self.name][0]
        if kind == "text":
            if self.op not in ("=", "==", "!="):
                raise ConditionError(f"{self.text}: {self.name} is text; use = or !=")
            if self.name == "mode":
                eq = modes.same_mode(str(v), str(self.value))
            else:
                eq = str(v).upper() == str(self.value).upper()
            return eq if self.op != "!=" else not eq
        if kind == "bool":
            return OPS[self.op](bool(v), bool(self.value))
        return OPS[self.op](float(v), float(self.value))

    def describe(self, snap: dict) -> str:
        v = snap.get(self.name)
        if isinstance(v, float):
            v = f"{v:.2f}"
        return f"{self.text} (now {self.name}={v if v is not None else '?'})"


_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off"}


def parse(text: str) -> Condition:
    m = _RE.match(text)
    if not m:
        raise ConditionError(f"cannot parse condition {text!r} (expected NAME, !NAME or NAME OP VALUE, "
                             "e.g. mode=AUTO.LOITER, alt>9.5, landed)")
    name = m.group("name").lower()
    name = ALIASES.get(name, name)
    if name not in VARIABLES:
        from fcuemu.iolib.argtypes import suggest

        raise ConditionError(f"unknown condition variable {m.group('name')!r}{suggest(name, VARIABLES)}; "
                             f"known: {', '.join(sorted(VARIABLES))}")
    kind = VARIABLES[name][0]
    negate = bool(m.group("neg"))
    op = m.group("op")
    raw = m.group("value")
    if op is None:
        if kind != "bool":
            example = f"{name}{'=' if kind == 'text' else '>'}..."
            raise ConditionError(f"{text!r}: {name} is a {kind}; compare it, e.g. {example}")
        return Condition(name, None, None, negate, text.strip())
    if negate:
        raise ConditionError(f"{text!r}: '!' only goes with a bare boolean; use != instead")
    raw = raw.strip().strip("'\"")
    if kind == "number":
        try:
            value: object = float(raw)
        except ValueError:
            raise ConditionError(f"{text!r}: {raw!r} is not a number") from None
    elif kind == "bool":
        low = raw.lower()
        if low in _TRUE:
            value = True
        elif low in _FALSE:
            value = False
        else:
            raise ConditionError(f"{text!r}: {raw!r} is not true/false")
        if op not in ("=", "==", "!="):
            raise ConditionError(f"{text!r}: {name} is true/false; use = or !=")
    else:
        if op not in ("=", "==", "!="):
            raise ConditionError(f"{text!r}: {name} is text; use = or !=")
        value = raw
        if name == "mode":
            try:
                value = modes.normalize(raw)
            except modes.UnknownMode as e:
                raise ConditionError(str(e)) from None
    return Condition(name, op, value, False, text.strip())


def parse_all(texts) -> list[Condition]:
    """Several conditions (all must hold); a single argument may also join them with ' and ' or ','."""
    out = []
    for t in texts:
        for part in re.split(r"\s+and\s+|,", t):
            if part.strip():
                out.append(parse(part))
    if not out:
        raise ConditionError("no condition given")
    return out


def all_hold(conds, snap: dict) -> bool:
    return all(c.evaluate(snap) for c in conds)
