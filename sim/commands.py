"""COMMAND_LONG the sim serves on its HIL link: disturbances and time control.

Disturbances (scenarios): COMMAND_LONG `SIM_DISTURB_CMD` (iolib.wire, MAV_CMD_USER_2), param1 =
1 wind (param2..4 = N, E, D m/s, param5 = gust std m/s), 2 fault (param2 = FAULT_IDS key,
param3 = value) or 3 pose (param2..4 = roll, pitch, yaw deg: the vehicle held still in that
attitude from the next physics step; param2 NaN lets it go); acked at once.

Time control (PX4 has none; CI users miss it most): COMMAND_LONG `SIM_CONTROL_CMD`
(iolib.wire, MAV_CMD_USER_1) on this link, relayed by the fcu from its clients:
  param1 = 0 run, 1 pause, 2 step param2 periods then pause; param3 = speed factor
  (NaN or < 0 keeps it). The COMMAND_ACK comes when the action is done (for a step:
  once the steps ran and the sim is paused again); its result_param2 is the vehicle
  time in ms. A paused sim keeps the link alive with heartbeats.

Any other command is answered UNSUPPORTED.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from fcuemu.iolib.wire import (DISTURB_FAULT, DISTURB_POSE, DISTURB_WIND, FAULT_IDS, SIM_CONTROL_CMD, SIM_DISTURB_CMD, SIM_PAUSE,
                               SIM_RUN, SIM_STEP)


class SimCommands:
    """The command handlers of SimLink (link.py), which mixes them in.

    They act on the link's plant and its time-control state (`speed`, `paused`, `steps_left`,
    `pending_ack`) and answer through its `_send_msg`, `_truth_msg` and `_restart_pacing`.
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

    def _command(self, m) -> None:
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
