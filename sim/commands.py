"""COMMAND_LONG the sim serves on its HIL link: disturbances and time control.

Disturbances (scenarios): COMMAND_LONG `SIM_DISTURB_CMD` (iolib.wire, MAV_CMD_USER_2), param1 =
1 wind (param2..4 = N, E, D m/s, param5 = gust std m/s), 2 fault (param2 = FAULT_IDS key,
param3 = value), 3 failure (param2 = FAILURE_UNIT, param3 = FAILURE_TYPE, param4 = instance, 0 = all;
sim/faults.py: ACCEPTED, DENIED for an instance that does not exist, UNSUPPORTED for a pair not
modelled) or 4 pose (param2..4 = roll, pitch, yaw deg: the vehicle held still in that attitude
from the next physics step; param2 NaN lets it go); acked at once.

Time control (PX4 has none; CI users miss it most): COMMAND_LONG `SIM_CONTROL_CMD`
(iolib.wire, MAV_CMD_USER_1) on this link, relayed by the fcu from its clients:
  param1 = 0 run, 1 pause, 2 step param2 periods then pause; param3 = speed factor
  (NaN or < 0 keeps it). The COMMAND_ACK comes when the action is done (for a step:
  once the steps ran and the sim is paused again); its result_param2 is the vehicle
  time in ms: the time the plant stands at, whose sensor sample has not gone out yet
  (the firmware's last tick was one period earlier). Commands act at cycle boundaries
  (link.py), so a pause reports exactly where the vehicle stopped and a step of N
  periods moves it by exactly N. A run, pause or step that replaces a step still under
  way answers that step first (MAV_RESULT_FAILED, with the time it got to). A paused
  sim keeps the link alive with heartbeats.

Snapshots: COMMAND_LONG `SNAPSHOT_CMD` (iolib.wire), sent by the fcu, which does its own
part once the sim has acked (fcu/mavlink/snapshots.py). At the cycle boundary where it
arrives: param1 = SNAPSHOT_SAVE writes the sim's part for slot param2 (a part file in the
snapshot directory, which the fcu merges into the slot's snapshot file), SNAPSHOT_LOAD puts the
plant into the state of slot param2's file, SNAPSHOT_RESET into the state it had at start.
A load or reset leaves the sim paused there, cuts its step log back to that time and sends
the truth; a refusal (another airframe, a damaged file) is answered DENIED with the reason as
STATUSTEXT, and changes nothing.

Any other command is answered UNSUPPORTED.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from fcuemu.iolib import snapshot as snap
from fcuemu.iolib.wire import (DISTURB_FAILURE, DISTURB_FAULT, DISTURB_POSE, DISTURB_WIND, FAULT_IDS,
                               SIM_CONTROL_CMD, SIM_DISTURB_CMD, SIM_PAUSE, SIM_RUN, SIM_STEP, SNAPSHOT_CMD,
                               SNAPSHOT_LOAD, SNAPSHOT_RESET, SNAPSHOT_SAVE)

from . import snapshot as sim_snapshot
from .faults import FailureError


class SimCommands:
    """The command handlers of SimLink (link.py), which mixes them in.

    They act on the link's plant and its time-control state (`speed`, `paused`, `steps_left`,
    `pending_ack`, `k`, `snapshot_dir`, `start_state`, `log`) and answer through its `_send_msg`,
    `_truth_msg` and `_restart_pacing`.
    """

    def _disturb(self, m) -> int:
        kind = int(m.param1) if not math.isnan(m.param1) else -1
        if kind == DISTURB_WIND:
            gust = 0.0 if math.isnan(m.param5) else m.param5
            self.plant.set_wind((m.param2, m.param3, m.param4), gust)
            return mavlink.MAV_RESULT_ACCEPTED
        if kind == DISTURB_FAULT:
            name = FAULT_IDS.get(int(m.param2) if not math.isnan(m.param2) else -1)
            if name is None:
                return mavlink.MAV_RESULT_DENIED
            value = m.param3 if name.endswith("efficiency") else bool(m.param3 >= 0.5)
            self.plant.set_fault(name, value)
            return mavlink.MAV_RESULT_ACCEPTED
        if kind == DISTURB_FAILURE:
            unit, ftype, instance = (-1 if math.isnan(v) else int(round(v)) for v in (m.param2, m.param3, m.param4))
            try:
                self.plant.set_failure(unit, instance, ftype)
            except FailureError as e:
                return mavlink.MAV_RESULT_UNSUPPORTED if e.unsupported else mavlink.MAV_RESULT_DENIED
            return mavlink.MAV_RESULT_ACCEPTED
        if kind == DISTURB_POSE:
            if math.isnan(m.param2):
                self.plant.hold_pose(None)
                return mavlink.MAV_RESULT_ACCEPTED
            angles = (m.param2, m.param3, 0.0 if math.isnan(m.param4) else m.param4)
            if not all(math.isfinite(a) and abs(a) <= 720.0 for a in angles):
                return mavlink.MAV_RESULT_DENIED
            self.plant.hold_pose(tuple(math.radians(a) for a in angles))
            return mavlink.MAV_RESULT_ACCEPTED
        return mavlink.MAV_RESULT_DENIED

    def _snapshot(self, m) -> int:
        action = int(m.param1) if not math.isnan(m.param1) else -1
        slot = int(m.param2) if not math.isnan(m.param2) else 0
        if not self.lockstep:
            self._say(4, "snapshots need a lockstep vehicle")
            return mavlink.MAV_RESULT_UNSUPPORTED
        try:
            if action == SNAPSHOT_RESET:
                self._restore(self.start_state, "the start state")
                return mavlink.MAV_RESULT_ACCEPTED
            if action not in (SNAPSHOT_SAVE, SNAPSHOT_LOAD):
                return mavlink.MAV_RESULT_DENIED
            if self.snapshot_dir is None:
                raise snap.SnapshotError("no snapshot directory (--snapshot-dir)")
            if action == SNAPSHOT_SAVE:
                snap.write(snap.part_path(self.snapshot_dir, slot, sim_snapshot.PART), sim_snapshot.meta(self.plant),
                           {sim_snapshot.PART: sim_snapshot.capture(self.plant, self.k)}, durable=False)
                return mavlink.MAV_RESULT_ACCEPTED
            path = snap.slot_path(self.snapshot_dir, slot)
            meta, parts = snap.read(path)
            sim_snapshot.check(meta, self.plant, path)
            if sim_snapshot.PART not in parts:
                raise snap.SnapshotError(f"{path}: holds no sim part")
            self._restore(parts[sim_snapshot.PART], path)
            return mavlink.MAV_RESULT_ACCEPTED
        except (snap.SnapshotError, OSError) as e:
            self._say(3, f"snapshot refused: {e}")
            return mavlink.MAV_RESULT_DENIED

    def _restore(self, data: bytes, what: str) -> None:
        self.k = sim_snapshot.restore(data, self.plant, what)  # all or nothing
        if self.pending_ack:
            cmd, sysid, compid = self.pending_ack
            self.pending_ack = None
            self._ack(cmd, mavlink.MAV_RESULT_FAILED, sysid, compid)
        self.paused = True
        self.steps_left = -1
        if self.log is not None:
            self.log.cut(self.plant.time_us)
        self._restart_pacing()
        self._send_msg(self._truth_msg())

    def _say(self, severity: int, text: str) -> None:
        """On stderr, and as STATUSTEXT (50-byte chunks, MAVLink 2 id / chunk_seq) for the fcu to relay."""
        print(f"sim: {text}", file=self.out, flush=True)
        data = f"sim: {text}".encode("utf-8", "replace")
        chunks = [data[i:i + 50] for i in range(0, len(data), 50)] or [b""]
        if len(chunks) > 1 and len(chunks[-1]) == 50:
            chunks.append(b"")
        self._text_id = getattr(self, "_text_id", 0) % 65535 + 1
        for seq, chunk in enumerate(chunks):
            self._send_msg(mavlink.MAVLink_statustext_message(severity, chunk, self._text_id if len(chunks) > 1 else 0,
                                                              seq))

    def _command(self, m) -> None:
        if m.command == SNAPSHOT_CMD:
            self._ack(m.command, self._snapshot(m), m.get_srcSystem(), m.get_srcComponent())
            return
        if m.command == SIM_DISTURB_CMD:
            self._ack(m.command, self._disturb(m), m.get_srcSystem(), m.get_srcComponent())
            return
        if m.command != SIM_CONTROL_CMD:
            self._ack(m.command, mavlink.MAV_RESULT_UNSUPPORTED, m.target_system, m.get_srcComponent(),
                      m.get_srcSystem())
            return
        action = int(m.param1) if not math.isnan(m.param1) else -1
        if not math.isnan(m.param3) and m.param3 >= 0:
            self.speed = float(m.param3)
            self._restart_pacing()
        src = (m.get_srcSystem(), m.get_srcComponent())
        if action in (SIM_RUN, SIM_PAUSE, SIM_STEP) and self.pending_ack:
            cmd, sysid, compid = self.pending_ack  # a step under way, replaced by this command
            self.pending_ack = None
            self._ack(cmd, mavlink.MAV_RESULT_FAILED, sysid, compid)
        if action == SIM_RUN:
            self.paused = False
            self.steps_left = -1
            self._restart_pacing()
            self._ack(m.command, mavlink.MAV_RESULT_ACCEPTED, *src)
        elif action == SIM_PAUSE:
            self.paused = True
            self.steps_left = -1
            self._send_msg(self._truth_msg())
            self._ack(m.command, mavlink.MAV_RESULT_ACCEPTED, *src)
        elif action == SIM_STEP:
            n = int(m.param2) if not math.isnan(m.param2) else 1
            if n < 0:
                self._ack(m.command, mavlink.MAV_RESULT_DENIED, *src)
                return
            self.paused = False
            self.steps_left = n
            self.pending_ack = (m.command,) + src
            self._restart_pacing()
            if n == 0:
                self._finish_steps()
        elif action == -1:  # only a speed change
            self._ack(m.command, mavlink.MAV_RESULT_ACCEPTED, *src)
        else:
            self._ack(m.command, mavlink.MAV_RESULT_DENIED, *src)

    def _finish_steps(self) -> None:
        self.paused = True
        self.steps_left = -1
        self._send_msg(self._truth_msg())
        if self.pending_ack:
            cmd, sysid, compid = self.pending_ack
            self.pending_ack = None
            self._ack(cmd, mavlink.MAV_RESULT_ACCEPTED, sysid, compid)

    def _ack(self, command, result, target_system, target_component, *_):
        t_ms = self.plant.time_us // 1000
        self._send_msg(mavlink.MAVLink_command_ack_message(
            command, result, 0, min(t_ms, 2**31 - 1), target_system, target_component))
