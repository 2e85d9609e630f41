"""`gcs snapshot save|load|reset`: the complete state of a lockstep fcuemu vehicle, saved and restored.

Over MAVLink (COMMAND_LONG SNAPSHOT_CMD, iolib.wire) the vehicle keeps snapshots in numbered
slots of its snapshot directory; any client can save and load slots. A FILE needs that directory
on this machine (the vehicle's default, iolib.snapshot.default_snapshot_dir(sysid), or --snapshot-dir):
`save FILE` copies the slot there, `load FILE` checks the file (format, version, integrity) and
copies it into a slot first. A refusal (another airframe, a damaged file) is one line, exit 1,
and the vehicle is unchanged.
"""

from __future__ import annotations

import os

from fcuemu.iolib import snapshot as snap
from fcuemu.iolib.wire import SNAPSHOT_CMD, SNAPSHOT_LOAD, SNAPSHOT_RESET, SNAPSHOT_SAVE

from ..session import EXIT_FILE, GcsError, Session, _expect_ok

LOAD_SLOT = 999_998  # where `load FILE` puts the file


def _snapshot_dir(s: Session, a) -> str:
    d = a.snapshot_dir or snap.default_snapshot_dir(s.sysid)
    if not os.path.isdir(d):
        raise GcsError(EXIT_FILE, f"the vehicle's snapshot directory {d} is not on this machine "
                                  "(give --snapshot-dir, or use slots only: --slot N without FILE)")
    return d


def _read(path: str):
    try:
        return snap.read(path)
    except snap.SnapshotError as e:
        raise GcsError(EXIT_FILE, str(e)) from None


def _do(s: Session, action: int, slot: int, what: str) -> float:
    res = s.cmd.long(SNAPSHOT_CMD, float(action), float(slot))
    _expect_ok(what, res)
    return res.result_param2 / 1000.0


def cmd_snapshot_save(s: Session, a) -> dict:
    t = _do(s, SNAPSHOT_SAVE, a.slot, "snapshot save")
    doc = {"slot": a.slot, "time_s": t}
    if a.file:
        src = snap.slot_path(_snapshot_dir(s, a), a.slot)
        try:
            meta, parts = snap.read(src)
            snap.write(a.file, meta, parts)
        except (snap.SnapshotError, OSError) as e:
            raise GcsError(EXIT_FILE, f"snapshot save: {e}") from None
        doc["file"] = a.file
    s.out.line(f"saved slot {a.slot} at t = {t:.3f} s" + (f" to {a.file}" if a.file else ""))
    return doc


def cmd_snapshot_load(s: Session, a) -> dict:
    slot = a.slot
    if a.file:
        meta, parts = getattr(a, "preloaded", {}).get("snapshot") or _read(a.file)
        slot = LOAD_SLOT if a.slot is None else a.slot
        snap.write(snap.slot_path(_snapshot_dir(s, a), slot), meta, parts, durable=False)
    elif slot is None:
        raise GcsError(EXIT_FILE, "give FILE or --slot N")
    t = _do(s, SNAPSHOT_LOAD, slot, "snapshot load")
    s.out.line(f"restored t = {t:.3f} s (paused)" + (f" from {a.file}" if a.file else f" from slot {slot}"))
    return {"slot": slot, "time_s": t, "file": a.file}


def cmd_snapshot_reset(s: Session, a) -> dict:
    t = _do(s, SNAPSHOT_RESET, 0, "snapshot reset")
    s.out.line(f"reset to the start (t = {t:.3f} s, paused)")
    return {"time_s": t}
