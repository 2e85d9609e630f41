"""`gcs fence upload / download / clear` and `gcs rally upload / download / clear`: the geofence and the
rally points over the mission protocol (MISSION_TYPE_FENCE / _RALLY), from and to a QGC .plan file."""

from __future__ import annotations

import time

from pymavlink.dialects.v20 import common as mavlink

from ..files import fenceplan
from ..files.planfile import PlanError
from ..protocols.mission import MissionError
from ..session import EXIT_FILE, GcsError, Session
from .cmd_mission import _mission_error

_KINDS = {"fence": (mavlink.MAV_MISSION_TYPE_FENCE, "geofence", 0),
          "rally": (mavlink.MAV_MISSION_TYPE_RALLY, "rally points", 1)}


def load_items(kind: str, path: str) -> list:
    """The fence's or the rally points' items of a .plan file (GcsError, exit 5, for a bad one)."""
    try:
        return fenceplan.load(path)[_KINDS[kind][2]]
    except PlanError as e:
        raise GcsError(EXIT_FILE, str(e)) from None


def _upload(kind: str, s: Session, a) -> dict:
    items = getattr(a, "preloaded", {}).get("items") or load_items(kind, a.file)
    mt, what, _ = _KINDS[kind]
    t0 = time.monotonic()
    try:
        info = s.missions.upload(items, mission_type=mt, progress=lambda d, n: s.out.progress("upload", d, n))
    except MissionError as e:
        raise _mission_error(e) from None
    finally:
        s.out.end_progress()
    elapsed = time.monotonic() - t0
    s.out.line(f"uploaded {len(items)} {what} items from {a.file} in {elapsed:.2f} s")
    return {"file": a.file, "count": len(items), "elapsed_s": round(elapsed, 3), "retries": info.get("retries", 0)}


def _download(kind: str, s: Session, a) -> dict:
    mt, what, _ = _KINDS[kind]
    try:
        items = s.missions.download(mission_type=mt, progress=lambda d, n: s.out.progress("download", d, n))
    except MissionError as e:
        raise _mission_error(e) from None
    finally:
        s.out.end_progress()
    section = fenceplan.fence_section(items) if kind == "fence" else fenceplan.rally_section(items)
    doc = {"count": len(items), kind: section}
    if a.file:
        try:
            fenceplan.write(a.file, **{kind: items})
        except (OSError, ValueError) as e:
            raise GcsError(EXIT_FILE, f"cannot write {a.file}: {e}") from None
        doc["file"] = a.file
        s.out.line(f"downloaded {len(items)} {what} items to {a.file}")
    elif kind == "fence":
        s.out.line(f"{len(section['polygons'])} polygons, {len(section['circles'])} circles ({len(items)} items)")
        for p in section["polygons"]:
            s.out.line(f"  polygon {'inclusion' if p['inclusion'] else 'exclusion'}, {len(p['polygon'])} vertices")
        for c in section["circles"]:
            lat, lon = c["circle"]["center"]
            s.out.line(f"  circle {'inclusion' if c['inclusion'] else 'exclusion'}, radius {c['circle']['radius']:g} m"
                       f" at {lat:.7f}, {lon:.7f}")
    else:
        s.out.line(f"{len(items)} rally points")
        for lat, lon, alt in section["points"]:
            s.out.line(f"  {lat:.7f}, {lon:.7f}, {alt:g} m above home")
    return doc


def _clear(kind: str, s: Session, a) -> dict:
    mt, what, _ = _KINDS[kind]
    try:
        s.missions.clear(mt)
    except MissionError as e:
        raise _mission_error(e) from None
    s.out.line(f"{what} cleared")
    return {"cleared": True}


def cmd_fence_upload(s: Session, a) -> dict:
    return _upload("fence", s, a)


def cmd_fence_download(s: Session, a) -> dict:
    return _download("fence", s, a)


def cmd_fence_clear(s: Session, a) -> dict:
    return _clear("fence", s, a)


def cmd_rally_upload(s: Session, a) -> dict:
    return _upload("rally", s, a)


def cmd_rally_download(s: Session, a) -> dict:
    return _download("rally", s, a)


def cmd_rally_clear(s: Session, a) -> dict:
    return _clear("rally", s, a)
