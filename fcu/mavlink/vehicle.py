"""The vehicle side of MAVLink: what mavsdk, QGroundControl and `gcs` talk to.

One VehicleInterface serves every GCS/API link: it streams telemetry at each
link's rates (vehicle time), answers commands, parameters, missions, offboard and
manual input, turns firmware events into STATUSTEXT, and relays time-control
commands to the sim. Messages addressed to another system (or another
component of ours) are ignored, as a router would.
"""

from __future__ import annotations

import math
import time

from ..commander.result import ACCEPTED, IN_PROGRESS, UNSUPPORTED, DENIED, NAMES as RESULT_NAMES, CommandResult
from ..topics import ManualControl
from . import commands
from .commands import SIM_CONTROL_CMD
from .dialect import mavlink as m
from .params import ParamServer
from .streams import MSG_IDS, NAMES_BY_ID, NORMAL_RATES, ONBOARD_RATES, STREAMS

WALL_HEARTBEAT_S = 1.0
RETRANSMIT_MEMORY_S = 3.0
FLIGHT_SW_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | 255  # reported as PX4 v1.15.0 release


class LinkState:
    """Per-link stream table: message name -> interval (us, vehicle time) and next due time."""

    def __init__(self, ep, rates: dict):
        self.ep = ep
        self.interval_us = {name: int(1e6 / hz) for name, hz in rates.items() if hz > 0}
        self.next_us = {name: 0 for name in self.interval_us}
        self.last_heartbeat_wall = 0.0


class VehicleInterface:
    def __init__(self, fw, links, *, sysid: int, airframe: str = "", forward_to_sim=None,
                 clock_utc_us=None, onboard_links=("api",)):
        self.fw = fw
        self.sysid = sysid
        self.airframe = airframe
        self.links = [LinkState(ep, ONBOARD_RATES if ep.name in onboard_links else NORMAL_RATES) for ep in links]
        self._by_ep = {ls.ep: ls for ls in self.links}
        self._forward_to_sim = forward_to_sim
        self._clock_utc_us = clock_utc_us or (lambda: 0)
        self.params = ParamServer(fw.params, self.statustext)
        self.params.broadcast = self.broadcast
        self.truth = None
        self._sim_requests: list = []  # (endpoint, sysid, compid) awaiting a sim ack
        self._recent: dict = {}  # (src, command) -> (wall time, CommandResult)
        self._home_version = -1
        self._mission_state = None
        self.sched = None
        self.handlers = {
            "HEARTBEAT": self._on_heartbeat,
            "COMMAND_LONG": self._on_command,
            "COMMAND_INT": self._on_command,
            "PARAM_REQUEST_LIST": self._on_param,
            "PARAM_REQUEST_READ": self._on_param,
            "PARAM_SET": self._on_param,
            "TIMESYNC": self._on_timesync,
            "PING": self._on_ping,
            "MANUAL_CONTROL": self._on_manual,
        }

    # -- plumbing ---------------------------------------------------------------
    def add_tasks(self, sched) -> None:
        self.sched = sched
        sched.add("telemetry", 250, 300, self.task_telemetry)

    def time_boot_ms(self) -> int:
        return self.fw.time_us // 1000

    def utc_us(self) -> int:
        return self._clock_utc_us()

    def load_pct(self) -> float:
        if self.sched is None:
            return 0.0
        return sum(s["period_share_pct"] for s in self.sched.report().values())

    def broadcast(self, msg) -> None:
        for ls in self.links:
            ls.ep.send(msg)

    def statustext(self, severity: int, text: str) -> None:
        """STATUSTEXT on every link; long texts in 50-character chunks (MAVLink 2 id/chunk_seq)."""
        data = text.encode("utf-8", "replace")
        if len(data) <= 50:
            self.broadcast(m.MAVLink_statustext_message(severity, data, 0, 0))
            return
        self._text_id = (getattr(self, "_text_id", 0) % 65535) + 1
        chunks = [data[i:i + 50] for i in range(0, len(data), 50)]
        for seq, chunk in enumerate(chunks):
            self.broadcast(m.MAVLink_statustext_message(severity, chunk, self._text_id, seq))

    def flush_events(self) -> None:
        ev = self.fw.events
        if ev:
            for e in ev:
                self.statustext(e.severity, e.text)
            ev.clear()

    def send_heartbeats(self) -> None:
        hb = STREAMS["HEARTBEAT"].build(self)
        now = time.monotonic()
        for ls in self.links:
            ls.ep.send(hb)
            ls.last_heartbeat_wall = now

    # -- periodic ---------------------------------------------------------------
    def task_telemetry(self, t_us: int) -> None:
        self.flush_events()
        fw = self.fw
        if fw.home.version != self._home_version:
            self._home_version = fw.home.version
            msg = STREAMS["HOME_POSITION"].build(self)
            if msg is not None:
                self.broadcast(msg)
        ms = fw.mission
        if ms.reached:
            for seq in ms.reached:
                self.broadcast(m.MAVLink_mission_item_reached_message(seq))
            ms.reached.clear()
            self.broadcast(STREAMS["MISSION_CURRENT"].build(self))
        state = (ms.current, ms.state, len(ms.items))
        if state != self._mission_state:
            self._mission_state = state
            self.broadcast(STREAMS["MISSION_CURRENT"].build(self))
        built = {}
        wall = None
        for ls in self.links:
            nxt = ls.next_us
            for name, interval in ls.interval_us.items():
                if t_us < nxt[name]:
                    continue
                nxt[name] = t_us + interval if t_us - nxt[name] > interval else nxt[name] + interval
                msg = built.get(name, 0)
                if msg == 0:
                    msg = built[name] = STREAMS[name].build(self)
                if msg is not None:
                    ls.ep.send(msg)
                    if name == "HEARTBEAT":
                        if wall is None:
                            wall = time.monotonic()
                        ls.last_heartbeat_wall = wall
        self.params.tick()

    def wall_tick(self, now: float) -> None:
        """Wall-clock duties: at least 1 Hz heartbeats (a paused vehicle stays connected)."""
        hb = None
        for ls in self.links:
            if now - ls.last_heartbeat_wall >= WALL_HEARTBEAT_S:
                if hb is None:
                    hb = STREAMS["HEARTBEAT"].build(self)
                ls.ep.send(hb)
                ls.last_heartbeat_wall = now
        self.flush_events()
        self.params.tick()
        cutoff = now - RETRANSMIT_MEMORY_S
        for key in [k for k, (t, _) in self._recent.items() if t < cutoff]:
            del self._recent[key]

    # -- input -------------------------------------------------------------------
    def _for_us(self, msg) -> bool:
        ts = getattr(msg, "target_system", 0)
        if ts not in (0, self.sysid):
            return False
        tc = getattr(msg, "target_component", 0)
        return tc in (0, 1)

    def handle(self, ep, msgs) -> None:
        for msg in msgs:
            h = self.handlers.get(msg.get_type())
            if h is not None and self._for_us(msg):
                h(ep, msg)

    def _on_heartbeat(self, ep, msg) -> None:
        if msg.type == m.MAV_TYPE_GCS:
            self.fw.commander.failsafes.gcs_heartbeat(self.fw.time_us)

    def _on_param(self, ep, msg) -> None:
        self.params.handle(ep, msg)

    def _on_timesync(self, ep, msg) -> None:
        if msg.tc1 == 0:  # a request: answer with our (vehicle) time in ns
            ep.send(m.MAVLink_timesync_message(self.fw.time_us * 1000 + 1, msg.ts1))

    def _on_ping(self, ep, msg) -> None:
        if msg.target_system == 0:
            ep.send(m.MAVLink_ping_message(msg.time_usec, msg.seq, msg.get_srcSystem(), msg.get_srcComponent()))

    def _on_manual(self, ep, msg) -> None:
        if msg.target != self.sysid:
            return
        self.fw.set_manual(ManualControl(self.fw.time_us, msg.x / 1000.0, msg.y / 1000.0,
                                         max(0.0, msg.z / 1000.0), msg.r / 1000.0))

    # -- commands --------------------------------------------------------------------
    def _ack(self, ep, cmd_id: int, result: int, src, progress: int = 0, param2: int = 0) -> None:
        ep.send(m.MAVLink_command_ack_message(cmd_id, result, progress, param2, src[0], src[1]))

    def _on_command(self, ep, c) -> None:
        src = (c.get_srcSystem(), c.get_srcComponent())
        key = (src, c.command)
        confirmation = getattr(c, "confirmation", 0)
        if confirmation and key in self._recent:
            self._ack(ep, c.command, self._recent[key][1].code, src)
            return
        if c.command == SIM_CONTROL_CMD:
            self._relay_sim_control(ep, c, src)
            return
        t_us = self.fw.time_us
        if c.command in commands.HANDLERS:
            result = commands.HANDLERS[c.command](self, c, t_us)
        elif c.command in commands.REPLY_HANDLERS:
            result = commands.REPLY_HANDLERS[c.command](self, c, t_us, ep, src)
        else:
            result = CommandResult(UNSUPPORTED, "")
        self._recent[key] = (time.monotonic(), result)
        if result.code == IN_PROGRESS:
            return
        self._ack(ep, c.command, result.code, src)
        if result.code != ACCEPTED and result.reason:
            self.statustext(2 if result.code == DENIED else 4, result.reason)
        self.flush_events()

    def request_message(self, msg_id: int, ep, src, c) -> CommandResult:
        msg = self.build_requested(msg_id)
        if msg is None:
            return CommandResult(UNSUPPORTED if msg_id not in self.requestable_ids() else 1,
                                 f"message {msg_id} not available")
        ep.send(msg)
        return CommandResult(ACCEPTED)

    def requestable_ids(self) -> set:
        return set(MSG_IDS.values()) | {m.MAVLINK_MSG_ID_AUTOPILOT_VERSION, m.MAVLINK_MSG_ID_HIL_STATE_QUATERNION,
                                        m.MAVLINK_MSG_ID_FLIGHT_INFORMATION}

    def build_requested(self, msg_id: int):
        if msg_id == m.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return self.autopilot_version()
        if msg_id == m.MAVLINK_MSG_ID_HIL_STATE_QUATERNION:
            return self.truth
        if msg_id == m.MAVLINK_MSG_ID_FLIGHT_INFORMATION:
            c = self.fw.commander
            armed_utc = self.utc_us() - (self.fw.time_us - c.armed_since_us) if c.armed else 0
            return m.MAVLink_flight_information_message(self.time_boot_ms(), armed_utc, 0, 0, 0)
        name = NAMES_BY_ID.get(msg_id)
        if name is None:
            return None
        return STREAMS[name].build(self)

    def set_message_interval(self, ep, msg_id: int, interval_us: float) -> CommandResult:
        name = NAMES_BY_ID.get(msg_id)
        if name is None:
            return CommandResult(UNSUPPORTED, f"cannot stream message id {msg_id}")
        ls = self._by_ep[ep]
        if interval_us == 0:  # back to the default of this link
            default = (ONBOARD_RATES if ls.ep.name == "api" else NORMAL_RATES).get(name, 0)
            interval_us = 1e6 / default if default else -1
        if interval_us < 0:
            ls.interval_us.pop(name, None)
            return CommandResult(ACCEPTED)
        ls.interval_us[name] = max(1000, int(interval_us))
        ls.next_us[name] = self.fw.time_us
        return CommandResult(ACCEPTED)

    def autopilot_version(self):
        caps = (m.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | m.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | m.MAV_PROTOCOL_CAPABILITY_MISSION_INT | m.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | m.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE | m.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                | m.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | m.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT | m.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | m.MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION)
        custom = list(b"fcuemu\x00\x00")
        return m.MAVLink_autopilot_version_message(caps, FLIGHT_SW_VERSION, 0, 0, 0, custom, [0] * 8, [0] * 8,
                                                   0, 0, 0x4643550000000000 + self.sysid, [0] * 18)

    # -- time control relay -------------------------------------------------------------
    def _relay_sim_control(self, ep, c, src) -> None:
        pending = [r for r in self._sim_requests if r[1] == src]
        if pending and getattr(c, "confirmation", 0):
            self._ack(ep, c.command, IN_PROGRESS, src)  # still working on the first copy
            return
        if self._forward_to_sim is None:
            self._ack(ep, c.command, UNSUPPORTED, src)
            return
        self._sim_requests.append((ep, src))
        self._forward_to_sim(m.MAVLink_command_long_message(0, 0, c.command, 0, c.param1, c.param2, c.param3,
                                                            c.param4, c.param5, c.param6, c.param7))
        if c.param1 == 2:  # a step: tell the client it may take a while
            self._ack(ep, c.command, IN_PROGRESS, src)

    def on_sim_ack(self, ack) -> None:
        if not self._sim_requests:
            return
        ep, src = self._sim_requests.pop(0)
        self._recent[(src, ack.command)] = (time.monotonic(), CommandResult(ack.result))
        self._ack(ep, ack.command, ack.result, src, 0, ack.result_param2)

    def on_truth(self, msg) -> None:
        self.truth = msg
