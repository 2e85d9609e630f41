"""PX4 flight modes: names, custom_mode numbers, the DO_SET_MODE parameters. Pure.

PX4 packs its mode into HEARTBEAT.custom_mode as ``(main << 16) | (sub << 24)``
(valid when base_mode has MAV_MODE_FLAG_CUSTOM_MODE_ENABLED). A mode is set with
MAV_CMD_DO_SET_MODE (176): param1 = base mode flags (1 = custom mode enabled, | 128 to
stay armed), param2 = main mode, param3 = sub mode.
"""

from __future__ import annotations

from pymavlink.dialects.v20.common import MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MAV_MODE_FLAG_SAFETY_ARMED

from fcuemu.iolib.wire import PX4_MAIN_AUTO, PX4_MAIN_POSCTL, PX4_MODES
from fcuemu.iolib.wire import custom_mode as _pack
from fcuemu.iolib.wire import split_custom_mode

# What people type -> the PX4 name (QGroundControl's labels and MAVProxy's words).
ALIASES: dict[str, str] = {
    "HOLD": "AUTO.LOITER",
    "LOITER": "AUTO.LOITER",
    "MISSION": "AUTO.MISSION",
    "AUTO": "AUTO.MISSION",
    "RTL": "AUTO.RTL",
    "RETURN": "AUTO.RTL",
    "LAND": "AUTO.LAND",
    "TAKEOFF": "AUTO.TAKEOFF",
    "POSITION": "POSCTL",
    "ALTITUDE": "ALTCTL",
    "STABILIZE": "STABILIZED",
    "ORBIT": "POSCTL.ORBIT",
}

# Commanded modes offered by completion (the decoding-only ones stay out of the way).
COMMAND_MODES = [n for n in PX4_MODES if n not in ("TERMINATION", "AUTO.READY")]


class UnknownMode(ValueError):
    pass


def normalize(name: str) -> str:
    """The PX4 mode name for `name` (case-insensitive, aliases accepted); UnknownMode if none."""
    key = name.strip().upper()
    if key in PX4_MODES:
        return key
    if key in ALIASES:
        return ALIASES[key]
    from fcuemu.iolib.argtypes import suggest

    raise UnknownMode(f"unknown flight mode {name!r}{suggest(key, list(PX4_MODES) + list(ALIASES))} "
                      f"(PX4 modes: {', '.join(COMMAND_MODES)})")


def custom_mode(name: str) -> int:
    return _pack(*PX4_MODES[normalize(name)])


def mode_name(custom: int, base_mode: int = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) -> str:
    """The PX4 name of a HEARTBEAT's mode; 'UNKNOWN(main/sub)' for numbers we do not know."""
    if not base_mode & MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return f"BASE({base_mode})"
    main, sub = split_custom_mode(custom)
    for name, (m, s) in PX4_MODES.items():
        if m == main and s == sub:
            return name
    if main not in (PX4_MAIN_AUTO, PX4_MAIN_POSCTL):  # PX4 ignores the sub mode of the other main modes
        for name, (m, s) in PX4_MODES.items():
            if m == main and s == 0:
                return name
    return f"UNKNOWN({main}/{sub})"


def same_mode(a: str, b: str) -> bool:
    try:
        return normalize(a) == normalize(b)
    except UnknownMode:
        return a.upper() == b.upper()


def set_mode_params(name: str, armed: bool) -> tuple[float, float, float]:
    """(param1, param2, param3) of MAV_CMD_DO_SET_MODE for PX4 mode `name`."""
    main, sub = PX4_MODES[normalize(name)]
    base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
    return float(base), float(main), float(sub)


def complete(prefix: str) -> list[str]:
    """Mode names (and aliases) starting with `prefix`, case-insensitively, PX4 names first."""
    p = prefix.upper()
    names = [n for n in COMMAND_MODES if n.startswith(p)]
    names += [a for a in ALIASES if a.startswith(p) and a not in names]
    return names
