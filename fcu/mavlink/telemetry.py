"""Outgoing telemetry: the streams at each link's rates (vehicle time), STATUSTEXT, and messages on request.

Reads the firmware's topics only (`bus`), plus its parameters and stored mission; what a
message carries is translated in its own module under streams/. Stream intervals are per
link (SET_MESSAGE_INTERVAL), stretched by the link's rate control (links.py).
"""

from __future__ import annotations

import time

from ..commander.result import ACCEPTED, UNSUPPORTED, CommandResult
from .dialect import mavlink as m
from .streams import MSG_IDS, NAMES_BY_ID, STREAMS

_UNBUILT = object()
FLIGHT_SW_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | 255  # reported as PX4 v1.15.0 release


class Telemetry:
    """What the streams' `build(v)` see (bus, params, mission, frame, clocks) and the stream scheduler."""

    def __init__(self, fw, links, *, sysid: int, clock_utc_us=None, load_pct=None):
        self.bus = fw.bus
        self.params = fw.params
        self.mission = fw.mission
        self.frame = fw.frame
        self._fw = fw  # for the vehicle time and its events
        self.links = links
        self.sysid = sysid
        self._clock_utc_us = clock_utc_us or (lambda: 0)
        self._load_pct = load_pct or (lambda: 0.0)
        self.truth = None  # the sim's last HIL_STATE_QUATERNION (REQUEST_MESSAGE, logs)
        self._home = None
        self._mission_state = None
        self._text_id = 0

    # -- what the streams read -------------------------------------------------------------
    @property
    def time_us(self) -> int:
        return self._fw.time_us

    def time_boot_ms(self) -> int:
        return self._fw.time_us // 1000

    def utc_us(self) -> int:
        return self._clock_utc_us()

    def load_pct(self) -> float:
        return self._load_pct()

    # -- sending ---------------------------------------------------------------------------------
    def statustext(self, severity: int, text: str) -> None:
        """STATUSTEXT on every link; long texts in 50-character chunks (MAVLink 2 id/chunk_seq)."""
        data = text.encode("utf-8", "replace")
        if len(data) <= 50:
            self.links.broadcast(m.MAVLink_statustext_message(severity, data, 0, 0))
            return
        self._text_id = (self._text_id % 65535) + 1
        chunks = [data[i:i + 50] for i in range(0, len(data), 50)]
        if len(chunks[-1]) == 50:
            chunks.append(b"")  # the text ends with a NUL: an empty last chunk says so
        for seq, chunk in enumerate(chunks):
            self.links.broadcast(m.MAVLink_statustext_message(severity, chunk, self._text_id, seq))

    def flush_events(self) -> None:
        if self._fw.events:  # (every tick: most have none)
            for e in self._fw.take_events():
                self.statustext(e.severity, e.text)

    def heartbeat(self):
        return STREAMS["HEARTBEAT"].build(self)

    def send_heartbeats(self) -> None:
        hb = self.heartbeat()
        now = time.monotonic()
        for ls in self.links:
            ls.ep.send(hb)
            ls.last_heartbeat_wall = now

    def time_jump(self) -> None:
        """After a restore: home and the mission state go out again at the next tick."""
        self._home = None
        self._mission_state = None

    def mission_current(self):
        return STREAMS["MISSION_CURRENT"].build(self)

    # -- the telemetry task ------------------------------------------------------------------------
    def task(self, t_us: int) -> None:
        self.flush_events()
        bus = self.bus
        links = self.links
        if bus.home is not self._home:
            self._home = bus.home
            msg = STREAMS["HOME_POSITION"].build(self)
            if msg is not None:
                links.broadcast(msg)
        ms = self.mission
        if ms.reached:
            for seq in ms.reached:
                links.broadcast(m.MAVLink_mission_item_reached_message(seq))
            ms.reached.clear()
            links.broadcast(self.mission_current())
        state = (ms.current, ms.state, len(ms.items))
        if state != self._mission_state:
            self._mission_state = state
            links.broadcast(self.mission_current())
        built = {}  # fields of each stream due on this tick, built once for every link
        wall = None
        for ls in links:
            if t_us < ls.next_any_us:
                continue  # nothing due on this link (the common case at 250 Hz)
            nxt = ls.next_us
            soonest = None
            for name, interval in ls.send_interval_us.items():
                due = nxt[name]
                if t_us >= due:
                    due = nxt[name] = t_us + interval if t_us - due > interval else due + interval
                    f = built.get(name, _UNBUILT)
                    if f is _UNBUILT:
                        f = built[name] = STREAMS[name].fields(self)
                    if f is not None:
                        ls.ep.queue_fields(STREAMS[name].CLASS, f)
                        if name == "HEARTBEAT":
                            if wall is None:
                                wall = time.monotonic()
                            ls.last_heartbeat_wall = wall
                if soonest is None or due < soonest:
                    soonest = due
            ls.next_any_us = soonest if soonest is not None else 1 << 62
            ls.ep.flush()

    # -- per-link stream rates and messages on request ---------------------------------------
    def request_message(self, msg_id: int, ep) -> CommandResult:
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
            vs = self.bus.vehicle_status
            armed_utc = self.utc_us() - (self.time_us - vs.armed_since_us) if vs.armed else 0
            return m.MAVLink_flight_information_message(self.time_boot_ms(), armed_utc, 0, 0, 0)
        name = NAMES_BY_ID.get(msg_id)
        if name is None:
            return None
        return STREAMS[name].build(self)

    def set_message_interval(self, ep, msg_id: int, interval_us: float) -> CommandResult:
        name = NAMES_BY_ID.get(msg_id)
        if name is None:
            return CommandResult(UNSUPPORTED, f"cannot stream message id {msg_id}")
        ls = self.links.by_ep[ep]
        if interval_us == 0:  # back to the default of this link
            default = ls.default_rates.get(name, 0)
            interval_us = 1e6 / default if default else -1
        if interval_us < 0:
            ls.interval_us.pop(name, None)
            self.links.update_rates(ls)
            return CommandResult(ACCEPTED)
        ls.interval_us[name] = max(1000, int(interval_us))
        ls.next_us[name] = self.time_us
        ls.next_any_us = self.time_us
        self.links.update_rates(ls)
        return CommandResult(ACCEPTED)

    def get_message_interval(self, ep, msg_id: int) -> CommandResult:
        """MESSAGE_INTERVAL for `msg_id` on this link: interval us (vehicle time), -1 off, 0 not available."""
        name = NAMES_BY_ID.get(msg_id)
        if name is None:
            interval = 0
        else:
            interval = self.links.by_ep[ep].interval_us.get(name, -1)
        ep.send(m.MAVLink_message_interval_message(max(0, msg_id), interval))
        return CommandResult(ACCEPTED)

    def autopilot_version(self):
        caps = (m.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | m.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | m.MAV_PROTOCOL_CAPABILITY_MISSION_INT | m.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | m.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE | m.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                | m.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | m.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT | m.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | m.MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION | m.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | m.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY | m.MAV_PROTOCOL_CAPABILITY_FTP)
        custom = list(b"fcuemu\x00\x00")
        return m.MAVLink_autopilot_version_message(caps, FLIGHT_SW_VERSION, 0, 0, 0, custom, [0] * 8, [0] * 8,
                                                   0, 0, 0x4643550000000000 + self.sysid, [0] * 18)
