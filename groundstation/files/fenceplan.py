"""The geoFence and rallyPoints sections of a QGroundControl .plan file, as fence and rally items.

geoFence: {"polygons": [{"inclusion": bool, "polygon": [[lat, lon], ...], "version": 1}],
           "circles": [{"inclusion": bool, "circle": {"center": [lat, lon], "radius": m}, "version": 1}],
           "version": 2}
rallyPoints: {"points": [[lat, lon, alt above home], ...], "version": 2}
Items are MISSION_ITEM_INT-shaped (planfile.MissionItem): a polygon is one MAV_CMD_NAV_FENCE_POLYGON_VERTEX_*
item per vertex with param1 = the vertex count, a circle one MAV_CMD_NAV_FENCE_CIRCLE_* item with
param1 = the radius, a rally point one MAV_CMD_NAV_RALLY_POINT (frame GLOBAL_RELATIVE_ALT), as QGC sends them.
"""

from __future__ import annotations

import json
import math

from pymavlink.dialects.v20 import common as mavlink

from .planfile import MissionItem, PlanError

POLY_IN, POLY_OUT = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
CIRCLE_IN, CIRCLE_OUT = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
RALLY = mavlink.MAV_CMD_NAV_RALLY_POINT
FRAME_GLOBAL = mavlink.MAV_FRAME_GLOBAL
FRAME_RELATIVE = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT


def load(path: str) -> tuple[list[MissionItem], list[MissionItem]]:
    """(fence items, rally items) of a .plan file; PlanError naming the file and the field."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as e:
        raise PlanError(f"{path}: {e.strerror or e}") from None
    except ValueError as e:
        raise PlanError(f"{path}: not a .plan file (JSON: {e})") from None
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise PlanError(f"{path}: not a QGroundControl .plan file (fileType is not \"Plan\")")
    return fence_items(doc.get("geoFence") or {}, path), rally_items(doc.get("rallyPoints") or {}, path)


def _latlon(v, where: str) -> tuple[float, float]:
    if not (isinstance(v, (list, tuple)) and len(v) >= 2 and all(isinstance(c, (int, float)) for c in v[:2])):
        raise PlanError(f"{where}: expected [latitude, longitude]")
    lat, lon = float(v[0]), float(v[1])
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise PlanError(f"{where}: latitude / longitude {lat}, {lon} out of range")
    return lat, lon


def fence_items(section: dict, path: str = "<plan>") -> list[MissionItem]:
    if not isinstance(section, dict):
        raise PlanError(f"{path}: geoFence must be an object")
    items = []
    for i, poly in enumerate(section.get("polygons") or []):
        where = f"{path}: geoFence.polygons[{i}]"
        verts = poly.get("polygon") if isinstance(poly, dict) else None
        if not isinstance(verts, list) or len(verts) < 3:
            raise PlanError(f"{where}.polygon: a polygon needs 3 or more [latitude, longitude] vertices")
        cmd = POLY_IN if poly.get("inclusion", True) else POLY_OUT
        for k, v in enumerate(verts):
            lat, lon = _latlon(v, f"{where}.polygon[{k}]")
            items.append(MissionItem(cmd, FRAME_GLOBAL, float(len(verts)), 0.0, 0.0, 0.0, lat, lon, 0.0, False))
    for i, c in enumerate(section.get("circles") or []):
        where = f"{path}: geoFence.circles[{i}]"
        circ = c.get("circle") if isinstance(c, dict) else None
        if not isinstance(circ, dict):
            raise PlanError(f"{where}: expected {{\"circle\": {{\"center\": [lat, lon], \"radius\": m}}}}")
        lat, lon = _latlon(circ.get("center"), f"{where}.circle.center")
        r = circ.get("radius")
        if not isinstance(r, (int, float)) or not math.isfinite(r) or r <= 0:
            raise PlanError(f"{where}.circle.radius: a positive number of metres")
        cmd = CIRCLE_IN if c.get("inclusion", True) else CIRCLE_OUT
        items.append(MissionItem(cmd, FRAME_GLOBAL, float(r), 0.0, 0.0, 0.0, lat, lon, 0.0, False))
    return items


def rally_items(section: dict, path: str = "<plan>") -> list[MissionItem]:
    if not isinstance(section, dict):
        raise PlanError(f"{path}: rallyPoints must be an object")
    items = []
    for i, p in enumerate(section.get("points") or []):
        where = f"{path}: rallyPoints.points[{i}]"
        lat, lon = _latlon(p, where)
        alt = p[2] if len(p) > 2 else 0.0
        if not isinstance(alt, (int, float)) or not math.isfinite(alt):
            raise PlanError(f"{where}: the altitude (third value) must be a number")
        items.append(MissionItem(RALLY, FRAME_RELATIVE, 0.0, 0.0, 0.0, 0.0, lat, lon, float(alt), False))
    return items


def fence_section(items) -> dict:
    """The geoFence section for fence items downloaded from a vehicle."""
    polygons, circles = [], []
    i = 0
    items = list(items)
    while i < len(items):
        it = items[i]
        if it.command in (POLY_IN, POLY_OUT):
            n = max(1, int(it.param1))
            group = items[i:i + n]
            polygons.append({"inclusion": it.command == POLY_IN, "polygon": [[v.x, v.y] for v in group],
                             "version": 1})
            i += n
        elif it.command in (CIRCLE_IN, CIRCLE_OUT):
            circles.append({"inclusion": it.command == CIRCLE_IN,
                            "circle": {"center": [it.x, it.y], "radius": it.param1}, "version": 1})
            i += 1
        else:
            i += 1  # a return point: not part of QGC's geoFence section
    return {"circles": circles, "polygons": polygons, "version": 2}


def rally_section(items) -> dict:
    return {"points": [[it.x, it.y, it.z] for it in items], "version": 2}


def write(path: str, fence=None, rally=None) -> None:
    """A .plan file holding the given fence and / or rally items (an empty mission beside them)."""
    from fcuemu.iolib.files import atomic_write

    doc = {"fileType": "Plan", "geoFence": fence_section(fence or []), "groundStation": "QGroundControl",
           "mission": {"cruiseSpeed": 15, "firmwareType": 12, "globalPlanAltitudeMode": 1, "hoverSpeed": 5,
                       "items": [], "plannedHomePosition": [0, 0, 0], "vehicleType": 2, "version": 2},
           "rallyPoints": rally_section(rally or []), "version": 1}
    atomic_write(path, json.dumps(doc, indent=4, allow_nan=False) + "\n")
