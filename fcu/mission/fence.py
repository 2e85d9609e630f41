"""The stored geofence (MAVLink MISSION_TYPE_FENCE items, as PX4 keeps them) and its shapes.

Items, as MAVLink defines them (PX4's reading):
- MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION / _EXCLUSION (5001 / 5002): one item per vertex,
  param1 = the polygon's vertex count (>= 3), the polygon's vertices consecutive;
- MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION / _EXCLUSION (5003 / 5004): param1 = radius (m, > 0);
- MAV_CMD_NAV_FENCE_RETURN_POINT (5000): stored and given back on download (PX4 does not fly to it).
x / y are latitude / longitude in degE7, in a global frame. A bad list is refused as a whole
(MAV_MISSION_RESULT and a reason), leaving the stored fence as it was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .store import (GLOBAL_FRAMES, MISSION_INVALID_PARAM1, MISSION_INVALID_PARAM5_X, MISSION_INVALID_PARAM6_Y,
                    MISSION_INVALID_SEQUENCE, MISSION_NO_SPACE, MISSION_UNSUPPORTED, MISSION_UNSUPPORTED_FRAME,
                    RELATIVE_FRAMES, MissionError, MissionItem)

FENCE_RETURN_POINT = 5000
FENCE_POLYGON_INCLUSION = 5001
FENCE_POLYGON_EXCLUSION = 5002
FENCE_CIRCLE_INCLUSION = 5003
FENCE_CIRCLE_EXCLUSION = 5004
POLYGON_COMMANDS = (FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION)
CIRCLE_COMMANDS = (FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION)
SUPPORTED = (FENCE_RETURN_POINT, *POLYGON_COMMANDS, *CIRCLE_COMMANDS)
MAX_ITEMS = 256  # PX4's DM_KEY_FENCE_POINTS capacity (NUM_FENCE_ITEMS_SUPPORTED is larger on boards with more RAM)


@dataclass(frozen=True, slots=True)
class Polygon:
    inclusion: bool
    vertices: tuple[tuple[float, float], ...]  # (lat_deg, lon_deg)


@dataclass(frozen=True, slots=True)
class Circle:
    inclusion: bool
    lat_deg: float
    lon_deg: float
    radius_m: float


def parse(items) -> tuple[tuple, tuple[float, float] | None]:
    """(shapes, return point or None) of a fence list; MissionError for a list PX4 would not store."""
    items = tuple(items)
    if len(items) > MAX_ITEMS:
        raise MissionError(MISSION_NO_SPACE, f"{len(items)} fence items, at most {MAX_ITEMS} fit")
    shapes = []
    ret = None
    i = 0
    for k, it in enumerate(items):
        if it.seq != k:
            raise MissionError(MISSION_INVALID_SEQUENCE, f"fence item at position {k} has seq {it.seq}")
    while i < len(items):
        it = items[i]
        _check_position(it)
        if it.command == FENCE_RETURN_POINT:
            ret = (it.lat_deg, it.lon_deg)
            i += 1
        elif it.command in CIRCLE_COMMANDS:
            if not (math.isfinite(it.param1) and it.param1 > 0):
                raise MissionError(MISSION_INVALID_PARAM1, f"fence item {it.seq}: circle radius {it.param1} invalid")
            shapes.append(Circle(it.command == FENCE_CIRCLE_INCLUSION, it.lat_deg, it.lon_deg, float(it.param1)))
            i += 1
        elif it.command in POLYGON_COMMANDS:
            n = int(it.param1) if math.isfinite(it.param1) else 0
            if n < 3 or n != it.param1:
                raise MissionError(MISSION_INVALID_PARAM1,
                                   f"fence item {it.seq}: polygon vertex count {it.param1:g} invalid (3 or more)")
            group = items[i:i + n]
            if len(group) < n or any(v.command != it.command or v.param1 != it.param1 for v in group):
                raise MissionError(MISSION_INVALID_PARAM1,
                                   f"fence item {it.seq}: a polygon of {n} vertices needs {n} consecutive items "
                                   "of the same kind")
            for v in group:
                _check_position(v)
            shapes.append(Polygon(it.command == FENCE_POLYGON_INCLUSION, tuple((v.lat_deg, v.lon_deg) for v in group)))
            i += n
        else:
            raise MissionError(MISSION_UNSUPPORTED, f"fence item {it.seq}: command {it.command} is not a fence item")
    return tuple(shapes), ret


def validate_item(it: MissionItem) -> None:
    """MissionError for a single fence item PX4 would not store (the list is checked as a whole later)."""
    if it.command not in SUPPORTED:
        raise MissionError(MISSION_UNSUPPORTED, f"fence item {it.seq}: command {it.command} is not a fence item")
    _check_position(it)


def _check_position(it: MissionItem) -> None:
    if it.frame not in GLOBAL_FRAMES | RELATIVE_FRAMES:
        raise MissionError(MISSION_UNSUPPORTED_FRAME, f"fence item {it.seq}: frame {it.frame} not supported")
    if not -900000000 <= it.x <= 900000000:
        raise MissionError(MISSION_INVALID_PARAM5_X, f"fence item {it.seq}: latitude {it.x * 1e-7} out of range")
    if not -1800000000 <= it.y <= 1800000000:
        raise MissionError(MISSION_INVALID_PARAM6_Y, f"fence item {it.seq}: longitude {it.y * 1e-7} out of range")


class FenceStore:
    """The uploaded fence: its items (given back on download) and the shapes they make."""

    def __init__(self):
        self.items: tuple[MissionItem, ...] = ()
        self.shapes: tuple = ()
        self.return_point: tuple[float, float] | None = None
        self.version = 0  # bumped on every replacement

    def replace(self, items) -> None:
        items = tuple(items)
        shapes, ret = parse(items)
        self.items, self.shapes, self.return_point = items, shapes, ret
        self.version += 1

    def clear(self) -> None:
        self.replace(())

    def keep_shapes(self, shapes) -> None:
        """Fly with only these of the uploaded shapes (the rest could not hold; the items stay as uploaded)."""
        self.shapes = tuple(shapes)
