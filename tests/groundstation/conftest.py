"""A scriptable fake vehicle on loopback UDP, for protocol tests that need losses on demand.

It speaks just enough MAVLink (heartbeat, commands, parameters, missions) for the ground
station's protocol clients, and can drop chosen frames once, so retries are exercised
deterministically. The real vehicle is tested in tests/system/. Also `keyfile`: a signing key
file of the test's own ($GCS_SIGNING_KEY_FILE), so no test reads or writes the user's.
"""

from __future__ import annotations

import select
import socket
import struct
import threading
import time

import pytest
from pymavlink.dialects.v20 import common as m


class FakeVehicle:
    def __init__(self, sysid: int = 1, n_params: int = 60):
        self.sysid = sysid
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.mav = m.MAVLink(self, srcSystem=sysid, srcComponent=1)
        self.peer = None
        self.heartbeats = True
        self.base_mode = 1
        self.custom_mode = (4 << 16) | (3 << 24)
        # name -> (4 raw bytes, MAV_PARAM_TYPE)
        self.params = {}
        for i in range(n_params):
            if i % 2:
                self.params[f"P_INT_{i:02d}"] = (struct.pack("<i", i), m.MAV_PARAM_TYPE_INT32)
            else:
                self.params[f"P_REAL_{i:02d}"] = (struct.pack("<f", i / 4), m.MAV_PARAM_TYPE_REAL32)
        self.mission: list = []
        self.upload: list | None = None
        self.command_results: dict = {}  # MAV_CMD -> MAV_RESULT (default ACCEPTED)
        self.command_texts: dict = {}  # MAV_CMD -> STATUSTEXT sent with the ACK
        self.seen_commands: list = []  # (command, confirmation)
        # Frames to lose once: out ("ACK", cmd), ("PARAM_VALUE", i), ("REQ", seq), ("ITEM", seq), ("COUNT_OUT",),
        # ("ECHO", name), ("MACK",); in ("ITEM_IN", seq), ("COUNT_IN",).
        self.drop_once: set = set()
        self.mission_ack_result = m.MAV_MISSION_ACCEPTED
        self.by_index_requests: list = []
        self.received: list = []
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    # file-like for MAVLink.send
    def write(self, data: bytes) -> None:
        if self.peer is not None:
            try:
                self.sock.sendto(data, self.peer)
            except OSError:
                pass

    def _drop(self, key) -> bool:
        if key in self.drop_once:
            self.drop_once.discard(key)
            return True
        return False

    def send(self, msg, key=None) -> None:
        if key is not None and self._drop(key):
            return
        self.mav.send(msg)

    def names(self) -> list:
        return sorted(self.params)

    def value_msg(self, name: str):
        raw, ptype = self.params[name]
        names = self.names()
        # packed from the exact raw bytes (a float round trip could change a NaN payload)
        payload = raw + struct.pack("<HH16sB", len(names), names.index(name), name.encode(), ptype)

        class Raw(m.MAVLink_param_value_message):
            def pack(self_inner, mav, force_mavlink1=False):
                return self_inner._pack(mav, self_inner.crc_extra, payload, force_mavlink1)

        return Raw(name.encode(), 0.0, ptype, len(names), names.index(name))

    def _run(self) -> None:
        next_hb = 0.0
        while not self._stop:
            now = time.monotonic()
            if self.heartbeats and now >= next_hb and self.peer is not None:
                self.mav.send(m.MAVLink_heartbeat_message(m.MAV_TYPE_QUADROTOR, m.MAV_AUTOPILOT_PX4, self.base_mode,
                                                          self.custom_mode, m.MAV_STATE_STANDBY, 3))
                next_hb = now + 0.05
            r, _, _ = select.select([self.sock], [], [], 0.02)
            if not r:
                continue
            try:
                data, addr = self.sock.recvfrom(65535)
            except OSError:
                continue
            self.peer = addr
            for msg in self.mav.parse_buffer(data) or []:
                self.received.append(msg)
                self._handle(msg)

    def _handle(self, msg) -> None:
        t = msg.get_type()
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if t == "COMMAND_LONG":
            self.seen_commands.append((msg.command, msg.confirmation))
            result = self.command_results.get(msg.command, m.MAV_RESULT_ACCEPTED)
            if msg.command == m.MAV_CMD_COMPONENT_ARM_DISARM and result == 0:
                self.base_mode = 1 | (128 if msg.param1 > 0.5 else 0)
            self.send(m.MAVLink_command_ack_message(msg.command, result, 0, 0, src[0], src[1]), ("ACK", msg.command))
            if msg.command in self.command_texts:
                self.send(m.MAVLink_statustext_message(4, self.command_texts[msg.command].encode()))
        elif t == "PARAM_REQUEST_LIST":
            for i, name in enumerate(self.names()):
                self.send(self.value_msg(name), ("PARAM_VALUE", i))
        elif t == "PARAM_REQUEST_READ":
            names = self.names()
            if msg.param_index >= 0:
                self.by_index_requests.append(msg.param_index)
                name = names[msg.param_index] if msg.param_index < len(names) else None
            else:
                name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode()
                name = name.split("\x00")[0]
            if name in self.params:
                self.send(self.value_msg(name))
            else:
                self.send(m.MAVLink_param_error_message(src[0], src[1], (name or "").encode(), msg.param_index,
                                                        m.MAV_PARAM_ERROR_DOES_NOT_EXIST))
        elif t == "PARAM_SET":
            name = (msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode()).split("\x00")[0]
            buf = bytes(msg.get_msgbuf())
            raw = buf[10:10 + min(4, buf[1])].ljust(4, b"\x00")
            if name in self.params:
                self.params[name] = (raw, msg.param_type)
                self.send(self.value_msg(name), ("ECHO", name))
        elif t == "MISSION_COUNT":
            if self._drop(("COUNT_IN",)):
                return
            self.upload = [None] * msg.count
            self.send(m.MAVLink_mission_request_int_message(src[0], src[1], 0, msg.mission_type), ("REQ", 0))
        elif t == "MISSION_ITEM_INT":
            if self.upload is None or self._drop(("ITEM_IN", msg.seq)):
                return
            self.upload[msg.seq] = msg
            missing = [i for i, it in enumerate(self.upload) if it is None]
            if missing:
                self.send(m.MAVLink_mission_request_int_message(src[0], src[1], missing[0], msg.mission_type),
                          ("REQ", missing[0]))
            else:
                if self.mission_ack_result == m.MAV_MISSION_ACCEPTED:
                    self.mission = self.upload
                else:
                    self.send(m.MAVLink_statustext_message(4, b"Mission upload rejected: frame 7 not supported"))
                self.upload = None
                self.send(m.MAVLink_mission_ack_message(src[0], src[1], self.mission_ack_result, msg.mission_type),
                          ("MACK",))
        elif t == "MISSION_REQUEST_LIST":
            self.send(m.MAVLink_mission_count_message(src[0], src[1], len(self.mission), msg.mission_type),
                      ("COUNT_OUT",))
        elif t == "MISSION_REQUEST_INT":
            it = self.mission[msg.seq]
            self.send(m.MAVLink_mission_item_int_message(src[0], src[1], it.seq, it.frame, it.command, it.current,
                                                         it.autocontinue, it.param1, it.param2, it.param3, it.param4,
                                                         it.x, it.y, it.z, it.mission_type), ("ITEM", msg.seq))
        elif t == "MISSION_CLEAR_ALL":
            self.mission = []
            self.send(m.MAVLink_mission_ack_message(src[0], src[1], 0, msg.mission_type), ("CLEAR_ACK",))

    def close(self) -> None:
        self._stop = True
        self._thread.join(timeout=2)
        self.sock.close()


@pytest.fixture
def keyfile(tmp_path, monkeypatch):
    path = tmp_path / "state" / "signing.key"
    monkeypatch.setenv("GCS_SIGNING_KEY_FILE", str(path))
    monkeypatch.delenv("GCS_SIGNING_KEY", raising=False)
    return path


@pytest.fixture
def fake_vehicle():
    made = []

    def make(**kw):
        v = FakeVehicle(**kw)
        made.append(v)
        return v

    yield make
    for v in made:
        v.close()


@pytest.fixture
def gcs_link(fake_vehicle):
    """(fake vehicle, groundstation Link connected to it)."""
    from fcuemu.groundstation.link.connection import Link

    links = []

    def make(**kw):
        v = fake_vehicle(**kw)
        link = Link(f"udpout:127.0.0.1:{v.port}")
        links.append(link)
        link.wait_vehicle(None, 5.0)
        return v, link

    yield make
    for ln in links:
        ln.close()
