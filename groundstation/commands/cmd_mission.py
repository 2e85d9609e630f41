"""`gcs mission upload / download / clear / start / status`."""

from __future__ import annotations

import time

from pymavlink.dialects.v20 import common as mavlink

from ..files import planfile
from ..protocols.mission import MissionError
from ..session import (EXIT_FILE, EXIT_REFUSED, EXIT_TIMEOUT, NAN, GcsError, Session, _await, _clean, _expect_ok,
                      _set_mode)


def _mission_error(e: MissionError) -> GcsError:
    return GcsError(EXIT_TIMEOUT if e.timeout else EXIT_REFUSED, str(e), result=e.result_name, reason=e.reason)


def _load_plan(path: str) -> planfile.Mission:
    try:
        return planfile.load(path)
    except planfile.PlanError as e:
        raise GcsError(EXIT_FILE, str(e)) from None


def cmd_mission_upload(s: Session, a) -> dict:
    mission = getattr(a, "preloaded", {}).get("mission") or _load_plan(a.file)
    t0 = time.monotonic()
    try:
        info = s.missions.upload(mission.items, progress=lambda d, n: s.out.progress("upload", d, n))
    except MissionError as e:
        raise _mission_error(e) from None
    finally:
        s.out.end_progress()
    elapsed = time.monotonic() - t0
    doc = {"file": a.file, "count": len(mission.items), "elapsed_s": round(elapsed, 3),
           "retries": info.get("retries", 0)}
    if a.verify:
        try:
            back = s.missions.download()
        except MissionError as e:
            raise _mission_error(e) from None
        same = planfile.Mission(back).same_items(mission)
        doc["verified"] = same
        if not same:
            raise GcsError(EXIT_REFUSED, "mission verify failed: the vehicle's mission differs from the file", **doc)
    s.out.line(f"uploaded {len(mission.items)} items from {a.file} in {elapsed:.2f} s"
               + (", verified" if a.verify else ""))
    return doc


def cmd_mission_download(s: Session, a) -> dict:
    v = s.link.vehicle
    if v.home is None:
        s.request(mavlink.MAVLINK_MSG_ID_HOME_POSITION)  # for the file's planned home; arrives meanwhile
    t0 = time.monotonic()
    try:
        items = s.missions.download(progress=lambda d, n: s.out.progress("download", d, n))
    except MissionError as e:
        raise _mission_error(e) from None
    finally:
        s.out.end_progress()
    elapsed = time.monotonic() - t0
    if a.file and v.home is None:
        s.link.wait_for(lambda: v.home is not None, 1.0)
    mission = planfile.Mission(items, v.home)
    doc = {"count": len(items), "elapsed_s": round(elapsed, 3),
           "items": [_clean(dict(seq=k, command=it.command, name=it.name, frame=it.frame,
                                 params=list(it.params), autocontinue=it.autocontinue))
                     for k, it in enumerate(items)]}
    if a.file:
        try:
            planfile.save(mission, a.file, a.format)
        except (OSError, planfile.PlanError) as e:
            raise GcsError(EXIT_FILE, f"cannot write {a.file}: {e}") from None
        doc["file"] = a.file
        s.out.line(f"downloaded {len(items)} items to {a.file} in {elapsed:.2f} s")
    else:
        s.out.line(f"{len(items)} items")
        for k, it in enumerate(items):
            s.out.line(f"  {k:3d} {it.name:<18} frame {it.frame:<2} "
                       f"p1..4 {_p(it.param1)} {_p(it.param2)} {_p(it.param3)} {_p(it.param4)}  "
                       f"x {_p(it.x, 7)} y {_p(it.y, 7)} z {_p(it.z, 2)}")
    return doc


def _p(v, nd: int = 2) -> str:
    return "nan" if v != v else f"{v:.{nd}f}"


def cmd_mission_clear(s: Session, a) -> dict:
    try:
        s.missions.clear()
    except MissionError as e:
        raise _mission_error(e) from None
    s.out.line("mission cleared")
    return {"cleared": True}


def cmd_mission_start(s: Session, a) -> dict:
    res = s.cmd.long(mavlink.MAV_CMD_MISSION_START, float(a.first or 0), NAN)
    if res.result == mavlink.MAV_RESULT_UNSUPPORTED:
        if a.first:
            s.missions.set_current(a.first)
        return _set_mode(s, "AUTO.MISSION", a.timeout)
    _expect_ok("mission start", res)
    snap = _await(s, lambda sn: sn.get("mode") == "AUTO.MISSION", a.timeout, "mode AUTO.MISSION")
    doc = {"ack": res.to_dict(), "mode": snap.get("mode")}
    if a.wait:
        snap = _await(s, lambda sn: sn.get("mission_done") or (sn.get("landed") and sn.get("armed") is False
                                                              and sn.get("mission_state") != "ACTIVE"),
                      a.wait_timeout, "mission complete")
        doc.update(mission_state=snap.get("mission_state"), mission_seq=snap.get("mission_seq"))
        s.out.line(f"mission {snap.get('mission_state', 'finished').lower()}")
    else:
        s.out.line("mission started")
    return doc


def cmd_mission_status(s: Session, a) -> dict:
    v = s.link.vehicle
    if "MISSION_CURRENT" not in v.msgs:
        s.request(mavlink.MAVLINK_MSG_ID_MISSION_CURRENT)
    if not s.link.wait_for(lambda: "MISSION_CURRENT" in v.msgs, a.timeout):
        raise GcsError(EXIT_TIMEOUT, "no MISSION_CURRENT from the vehicle")
    snap = s.snap()
    with s.link.cond:
        reached = list(v.reached)
    doc = {"seq": snap.get("mission_seq"), "total": snap.get("mission_total"), "state": snap.get("mission_state"),
           "done": snap.get("mission_done"), "mode": snap.get("mode"), "reached": reached}
    total = doc["total"] or 0
    s.out.line(f"mission: {'item %d of %d' % (doc['seq'], total) if total else 'no items'}, {doc['state']}"
               f" (mode {doc['mode']})")
    return doc
