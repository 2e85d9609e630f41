"""Snapshots over MAVLink: COMMAND_LONG SNAPSHOT_CMD (iolib.wire) from any client, both processes.

    param1 = SNAPSHOT_SAVE (0), SNAPSHOT_LOAD (1) or SNAPSHOT_RESET (2); param2 = slot number.

A slot is the file `slot-N.fcuemu-snapshot` in the vehicle's snapshot directory (`--snapshot-dir`,
shared with the sim; default iolib.snapshot.default_snapshot_dir(sysid)). The fcu checks what it
can first (lockstep, a known action, for a load: the file's format, version, integrity and
parts, and that its own part unpickles), then relays the command to the sim, which acts at
its next cycle boundary. On the sim's ACCEPTED the fcu does its own part:
- save: merges the sim's part file with its own part into the slot's file (atomically);
- load / reset (the state at start, kept in memory): puts the firmware core and schedule into
  the snapshot's state, has the shell follow (process.py: its lockstep fields, the step log
  cut back to the snapshot's time), and announces the jump as a reboot does: vehicle time
  (time_boot_ms, TIMESYNC, SYSTEM_TIME) continues from the snapshot's time, every stream
  restarts at once with a HEARTBEAT first, HOME_POSITION and MISSION_CURRENT are sent again,
  every parameter whose value changed goes out as PARAM_VALUE (as PX4 does for a parameter
  changed on board), and a STATUSTEXT says what happened.
Then the client gets the final COMMAND_ACK, result_param2 = the vehicle time in ms. Any
refusal (the sim's: another airframe) comes with its reason as STATUSTEXT and changes nothing
in either process. One snapshot command at a time.
"""

from __future__ import annotations

import math
import os

from fcuemu.iolib import snapshot as snap
from fcuemu.iolib.wire import SNAPSHOT_CMD, SNAPSHOT_LOAD, SNAPSHOT_RESET, SNAPSHOT_SAVE

from .. import snapshot as fcu_snapshot
from ..commander.result import ACCEPTED, DENIED, CommandResult
from .dialect import mavlink as m

MAX_SLOT = 1_000_000
_NAMES = {SNAPSHOT_SAVE: "save", SNAPSHOT_LOAD: "load", SNAPSHOT_RESET: "reset"}


class SnapshotService:
    def __init__(self, fw, sched, vehicle, *, forward_to_sim, snapshot_dir: str | None, lockstep: bool,
                 on_restored):
        self.fw = fw
        self.sched = sched
        self.vehicle = vehicle
        self.forward_to_sim = forward_to_sim
        self.snapshot_dir = snapshot_dir
        self.lockstep = lockstep
        self.on_restored = on_restored  # (vehicle time us) -> None: the shell follows the core
        self.start = fcu_snapshot.capture(fw, sched)  # what a reset goes back to
        self.pending = None  # (ep, src, action, slot, loaded part or None)

    # -- from a client ------------------------------------------------------------------------
    def command(self, ep, c, src) -> None:
        action = -1 if math.isnan(c.param1) else int(c.param1)
        slot = 0 if math.isnan(c.param2) else int(c.param2)
        if not self.lockstep:
            return self._finish(ep, src, CommandResult(m.MAV_RESULT_UNSUPPORTED, "snapshots need a lockstep vehicle"))
        if self.pending is not None:
            return self._finish(ep, src, CommandResult(m.MAV_RESULT_TEMPORARILY_REJECTED,
                                                       "snapshot refused: another one is under way"))
        if action not in _NAMES or not 0 <= slot < MAX_SLOT:
            return self._finish(ep, src, CommandResult(DENIED, f"snapshot: unknown action {action} or slot {slot}"))
        loaded = None
        try:
            if action == SNAPSHOT_RESET:
                loaded = fcu_snapshot.load(self.start, self.fw, "the start state")
            elif self.snapshot_dir is None:
                raise snap.SnapshotError("no snapshot directory (--snapshot-dir)")
            elif action == SNAPSHOT_LOAD:
                path = snap.slot_path(self.snapshot_dir, slot)
                meta, parts = snap.read(path)
                if fcu_snapshot.PART not in parts or "sim" not in parts:
                    raise snap.SnapshotError(f"{path}: lacks the sim or the fcu part")
                loaded = (fcu_snapshot.load(parts[fcu_snapshot.PART], self.fw, path), meta)
        except snap.SnapshotError as e:
            return self._finish(ep, src, CommandResult(DENIED, f"snapshot refused: {e}"))
        self.pending = (ep, src, action, slot, loaded)
        self.forward_to_sim(m.MAVLink_command_long_message(0, 0, SNAPSHOT_CMD, 0, action, slot, 0, 0, 0, 0, 0))

    # -- the sim's answer ---------------------------------------------------------------------
    def on_sim_ack(self, ack) -> None:
        if self.pending is None:
            return
        ep, src, action, slot, loaded = self.pending
        self.pending = None
        if ack.result != m.MAV_RESULT_ACCEPTED:  # the sim said why (STATUSTEXT, relayed)
            return self._finish(ep, src, CommandResult(ack.result))
        t_ms = ack.result_param2
        try:
            if action == SNAPSHOT_SAVE:
                text = self._save(slot)
            else:
                part, meta = loaded if action == SNAPSHOT_LOAD else (loaded, {"time_us": 0})
                self._apply(part, int(meta["time_us"]))
                text = (f"vehicle state restored to t = {meta['time_us'] / 1e6:.3f} s" +
                        (f" (snapshot slot {slot})" if action == SNAPSHOT_LOAD else " (reset to the start)"))
        except (snap.SnapshotError, OSError) as e:
            return self._finish(ep, src, CommandResult(m.MAV_RESULT_FAILED, f"snapshot failed: {e}"))
        self.vehicle.statustext(6, text)
        self._finish(ep, src, CommandResult(ACCEPTED), t_ms)

    def _save(self, slot: int) -> str:
        part_file = snap.part_path(self.snapshot_dir, slot, "sim")
        try:
            meta, parts = snap.read(part_file)
        finally:
            try:
                os.unlink(part_file)
            except OSError:
                pass
        parts[fcu_snapshot.PART] = fcu_snapshot.capture(self.fw, self.sched)
        path = snap.slot_path(self.snapshot_dir, slot)
        snap.write(path, meta, parts)
        return f"snapshot slot {slot} saved at t = {meta['time_us'] / 1e6:.3f} s"

    def _apply(self, part, t_us: int) -> None:
        params = self.fw.params
        before = {n: params[n] for n in params.names()}
        old_us = self.fw.time_us
        fcu_snapshot.apply(part, self.sched)
        self.on_restored(t_us)
        v = self.vehicle
        v.time_jump(old_us)
        for name in params.names():
            if params[name] != before[name] or type(params[name]) is not type(before[name]):
                v.links.broadcast(v.params.value_msg(name))

    def _finish(self, ep, src, result: CommandResult, param2: int = 0) -> None:
        self.vehicle.finish_command(ep, src, SNAPSHOT_CMD, result, param2)
