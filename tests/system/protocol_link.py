"""A pymavlink client for the protocol-edge system tests (tests/system/test_protocol_*.py).

It talks MAVLink 2 as a ground station (sysid 255, compid 190) to a vehicle's extra
`udpin:127.0.0.1:0` endpoint, and waits on messages (never on fixed sleeps); every wait
has a wall-clock bound.
"""

from __future__ import annotations

import os
import time

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

mavutil.set_dialect("common")  # re-read MAVLINK20 even if another test imported mavutil first
m = mavutil.mavlink
NAN = float("nan")


class Link:
    def __init__(self, port: int, sysid: int = 255, compid: int = 190):
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid,
                                               source_component=compid)
        self.mav = self.conn.mav
        self.sysid, self.compid = sysid, compid
        self.texts: list[str] = []
        self._chunks: dict = {}
        self.periodic: dict = {}  # name -> [interval s, callable, last sent, vehicle ms then]: streams kept up
        self.last_sent_boot_ms: dict = {}  # name -> vehicle time (last_boot_ms) when the stream last sent
        self.last_boot_ms = 0  # vehicle time of the newest message that carried one
        self.target = None
        deadline = time.monotonic() + 15.0
        while self.target is None:  # the vehicle answers whoever sent to it: say hello until it does
            assert time.monotonic() < deadline, "no HEARTBEAT from the vehicle's autopilot"
            self.heartbeat()
            hb = self.recv("HEARTBEAT", 1.0, lambda h: h.get_srcComponent() == 1)
            if hb is not None:
                self.target = hb.get_srcSystem()

    def close(self) -> None:
        self.conn.close()

    def heartbeat(self) -> None:
        self.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, m.MAV_STATE_ACTIVE)

    def keep(self, name: str, interval_s: float, fn) -> None:
        """Call `fn` every `interval_s` wall seconds while waiting for messages (a stream)."""
        self.periodic[name] = [interval_s, fn, 0.0]

    def stop(self, name: str) -> int:
        """Stop a stream; returns the vehicle time (ms, as last heard) of its last message."""
        self.periodic.pop(name, None)
        return self.last_sent_boot_ms.get(name, self.last_boot_ms)

    def pump(self, seconds: float) -> None:
        """Keep the streams going for `seconds` of wall time, reading whatever arrives."""
        self.recv("__none__", seconds)

    def recv(self, types, timeout: float, cond=None):
        """The next message of `types` (name or list) satisfying `cond`, or None after `timeout` s."""
        types = [types] if isinstance(types, str) else list(types)
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            if self.periodic:
                now = time.monotonic()
                for name, entry in self.periodic.items():
                    if now - entry[2] >= entry[0]:
                        entry[2] = now
                        entry[1]()
                        self.last_sent_boot_ms[name] = self.last_boot_ms
            msg = self.conn.recv_match(blocking=True, timeout=min(left, 0.02 if self.periodic else 0.2))
            if msg is None:
                continue
            self._note(msg)
            if msg.get_type() in types and (cond is None or cond(msg)):
                return msg

    def _note(self, msg) -> None:
        boot_ms = getattr(msg, "time_boot_ms", None)
        if boot_ms is not None and msg.get_srcComponent() == 1:
            self.last_boot_ms = boot_ms
        if msg.get_type() == "STATUSTEXT":
            if msg.id:  # a chunk of a long text (MAVLink 2 id / chunk_seq): keep the text so far
                msg.text = self._chunks[msg.id] = self._chunks.get(msg.id, "") + msg.text
            self.texts.append(msg.text)

    def drain(self) -> None:
        """Read everything already waiting. A link nobody read for a while has a full socket buffer
        (telemetry), where the kernel would drop the answer to what we send next."""
        while (msg := self.conn.recv_match(blocking=False)) is not None:
            self._note(msg)

    def expect(self, types, timeout: float = 5.0, cond=None, what: str = ""):
        msg = self.recv(types, timeout, cond)
        assert msg is not None, f"no {what or types} within {timeout} s"
        return msg

    def text(self, fragment: str, timeout: float = 5.0) -> str:
        """Wait for a STATUSTEXT containing `fragment` (also one that already arrived)."""
        for t in self.texts:
            if fragment in t:
                return t
        msg = self.expect("STATUSTEXT", timeout, lambda s: fragment in s.text, f"STATUSTEXT '{fragment}'")
        return msg.text

    # -- commands ----------------------------------------------------------------------
    def command(self, cmd: int, *params, confirmation: int = 0, target_system=None, target_component: int = 1,
                timeout: float = 3.0, expect_ack: bool = True):
        p = list(params) + [NAN] * (7 - len(params))
        ts = self.target if target_system is None else target_system
        self.drain()
        self.mav.command_long_send(ts, target_component, cmd, confirmation, *p)
        if not expect_ack:
            return None
        return self.expect("COMMAND_ACK", timeout, lambda a: a.command == cmd, f"COMMAND_ACK for {cmd}")

    def request(self, msg_id: int, name: str, timeout: float = 3.0):
        """REQUEST_MESSAGE: returns (COMMAND_ACK, the message or None); the message may come before the ack."""
        self.drain()
        self.mav.command_long_send(self.target, 1, m.MAV_CMD_REQUEST_MESSAGE, 0, msg_id, *([NAN] * 6))
        ack = got = None
        deadline = time.monotonic() + timeout
        while ack is None or (got is None and ack.result == m.MAV_RESULT_ACCEPTED):
            left = deadline - time.monotonic()
            msg = self.recv(["COMMAND_ACK", name], left,
                            lambda x: x.get_type() == name or x.command == m.MAV_CMD_REQUEST_MESSAGE) if left > 0 else None
            if msg is None:
                break
            if msg.get_type() == "COMMAND_ACK":
                ack = msg
            else:
                got = msg
        assert ack is not None, f"no COMMAND_ACK for REQUEST_MESSAGE {name}"
        return ack, got

    def command_int(self, cmd: int, frame: int, p1=NAN, p2=NAN, p3=NAN, p4=NAN, x=0, y=0, z=NAN,
                    timeout: float = 3.0):
        self.drain()
        self.mav.command_int_send(self.target, 1, frame, cmd, 0, 0, p1, p2, p3, p4, x, y, z)
        return self.expect("COMMAND_ACK", timeout, lambda a: a.command == cmd, f"COMMAND_ACK for {cmd}")

    def set_mode(self, main: int, sub: int = 0):
        return self.command(m.MAV_CMD_DO_SET_MODE, m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, main, sub)

    def wait_armable(self, timeout: float = 20.0) -> None:
        self.expect("SYS_STATUS", timeout, lambda s: s.onboard_control_sensors_health & m.MAV_SYS_STATUS_PREARM_CHECK,
                    "SYS_STATUS with PREARM_CHECK healthy")
        self.expect("HOME_POSITION", timeout, None, "HOME_POSITION")

    # -- parameters ----------------------------------------------------------------------
    def param_set(self, name: str, raw: float, ptype: int) -> None:
        self.drain()
        self.mav.param_set_send(self.target, 1, name.encode(), raw, ptype)

    def param_read(self, name: str, timeout: float = 3.0):
        self.mav.param_request_read_send(self.target, 1, name.encode(), -1)
        return self.expect("PARAM_VALUE", timeout, lambda p: p.param_id == name, f"PARAM_VALUE {name}")

    # -- missions -----------------------------------------------------------------------
    def item(self, seq: int, lat: float, lon: float, alt: float, command: int = m.MAV_CMD_NAV_WAYPOINT,
             frame: int = m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, p1=0.0, p2=1.0, p3=0.0, p4=NAN, mission_type=0):
        return m.MAVLink_mission_item_int_message(self.target, 1, seq, frame, command, 0, 1, p1, p2, p3, p4,
                                                  int(round(lat * 1e7)), int(round(lon * 1e7)), alt, mission_type)

    def upload(self, items, timeout: float = 10.0):
        """A clean upload, answering each request once; returns the final MISSION_ACK."""
        self.drain()
        self.mav.mission_count_send(self.target, 1, len(items), 0)
        deadline = time.monotonic() + timeout
        while True:
            msg = self.expect(["MISSION_REQUEST_INT", "MISSION_ACK"], max(0.1, deadline - time.monotonic()))
            if msg.get_type() == "MISSION_ACK":
                return msg
            self.mav.send(items[msg.seq])

    def download(self, timeout: float = 10.0) -> list:
        self.mav.mission_request_list_send(self.target, 1, 0)
        n = self.expect("MISSION_COUNT", timeout).count
        out = []
        for seq in range(n):
            self.mav.mission_request_int_send(self.target, 1, seq, 0)
            out.append(self.expect("MISSION_ITEM_INT", timeout, lambda i, s=seq: i.seq == s))
        self.mav.mission_ack_send(self.target, 1, m.MAV_MISSION_ACCEPTED, 0)
        return out
