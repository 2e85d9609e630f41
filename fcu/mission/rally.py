"""The stored rally (safe) points: MAVLink MISSION_TYPE_RALLY items, MAV_CMD_NAV_RALLY_POINT (5100).

x / y are latitude / longitude in degE7, z the altitude: AMSL in a global frame, above home in a
relative one. Return mode may fly to the nearest one instead of home (RTL_TYPE, fcu/modes/rtl.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .store import (GLOBAL_FRAMES, MISSION_INVALID_PARAM5_X, MISSION_INVALID_PARAM6_Y, MISSION_INVALID_PARAM7,
                    MISSION_INVALID_SEQUENCE, MISSION_NO_SPACE, MISSION_UNSUPPORTED, MISSION_UNSUPPORTED_FRAME,
                    RELATIVE_FRAMES, MissionError, MissionItem)

RALLY_POINT = 5100
MAX_ITEMS = 16  # PX4's NUM_SAFE_POINTS


@dataclass(frozen=True, slots=True)
class RallyPoint:
    lat_deg: float
    lon_deg: float
    alt_m: float
    relative: bool  # alt_m above home (else AMSL)


def parse(items) -> tuple[RallyPoint, ...]:
    items = tuple(items)
    if len(items) > MAX_ITEMS:
        raise MissionError(MISSION_NO_SPACE, f"{len(items)} rally points, at most {MAX_ITEMS} fit")
    for k, it in enumerate(items):
        if it.seq != k:
            raise MissionError(MISSION_INVALID_SEQUENCE, f"rally item at position {k} has seq {it.seq}")
        validate_item(it)
    return tuple(RallyPoint(it.lat_deg, it.lon_deg, float(it.z), it.frame in RELATIVE_FRAMES) for it in items)


def validate_item(it: MissionItem) -> None:
    """MissionError for a rally item PX4 would not store."""
    if it.command != RALLY_POINT:
        raise MissionError(MISSION_UNSUPPORTED, f"rally item {it.seq}: command {it.command} is not a rally point")
    if it.frame not in GLOBAL_FRAMES | RELATIVE_FRAMES:
        raise MissionError(MISSION_UNSUPPORTED_FRAME, f"rally item {it.seq}: frame {it.frame} not supported")
    if not -900000000 <= it.x <= 900000000:
        raise MissionError(MISSION_INVALID_PARAM5_X, f"rally item {it.seq}: latitude {it.x * 1e-7} out of range")
    if not -1800000000 <= it.y <= 1800000000:
        raise MissionError(MISSION_INVALID_PARAM6_Y, f"rally item {it.seq}: longitude {it.y * 1e-7} out of range")
    if not math.isfinite(it.z):
        raise MissionError(MISSION_INVALID_PARAM7, f"rally item {it.seq}: altitude is not a number")


class RallyStore:
    """The uploaded rally points (given back on download)."""

    def __init__(self):
        self.items: tuple[MissionItem, ...] = ()
        self.points: tuple[RallyPoint, ...] = ()
        self.version = 0

    def replace(self, items) -> None:
        items = tuple(items)
        self.points = parse(items)
        self.items = items
        self.version += 1

    def clear(self) -> None:
        self.replace(())
