"""A live MAVLink link for the viewer: read on its own thread, never slowed by the drawing.

The reader thread only receives and decodes (mavdecode.TelemetryDecoder keeps every sample
and the latest of each); the viewer draws the latest state at its own frame rate and skips
what came in between, so a lockstep vehicle running faster than real time is never held
back (UDP: what a slow reader does not take, the kernel drops; it never blocks the sender).

It talks like an observer, not a ground station: heartbeats as MAV_TYPE_ONBOARD_CONTROLLER
(so it never masks a vehicle's GCS-link-loss failsafe), the stream rates it draws from
(SET_MESSAGE_INTERVAL on its own link), requests for HOME_POSITION and GPS_GLOBAL_ORIGIN,
and the mission protocol's download (the mission again whenever MISSION_CURRENT shows a new
one, the geofence once) so planned items are shown.
"""

from __future__ import annotations

import os
import threading
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from .mavdecode import TYPE_FENCE, TYPE_MISSION, TelemetryDecoder  # noqa: E402

m = mavutil.mavlink
VIEW_SYSID, VIEW_COMPID = 250, 192
LOST_S = 5.0  # no telemetry for this long (wall): the vehicle is gone
RETRY_S, TRIES = 1.0, 5
# What the view asks each stream for (Hz of vehicle time; SET_MESSAGE_INTERVAL, per link): a
# vehicle's default for a spare link can be as low as 1 Hz.
STREAM_HZ = {"ATTITUDE_QUATERNION": 50.0, "LOCAL_POSITION_NED": 50.0, "POSITION_TARGET_LOCAL_NED": 20.0,
             "ATTITUDE_TARGET": 50.0, "SERVO_OUTPUT_RAW": 20.0, "BATTERY_STATUS": 2.0, "HEARTBEAT": 2.0}
STREAM_REQUESTS = 3  # times (once a second) the rates are asked for: a request can be lost


def pymavlink_url(url: str) -> str:
    """Accept MAVSDK-style `udpin://host:port` as well as pymavlink's `udpin:host:port`."""
    for scheme in ("udpin", "udpout", "udp", "tcp", "tcpin", "serial"):
        if url.startswith(scheme + "://"):
            rest = url[len(scheme) + 3:]
            return rest if scheme == "serial" else f"{scheme}:{rest}"
    return url


class MissionDownload:
    """The mission protocol's download as a state machine driven by the reader thread."""

    def __init__(self, link: "LiveLink"):
        self.link = link
        self.queue: list[int] = []  # mission types still to fetch
        self.active: int | None = None
        self.expect: int | None = None  # None: waiting for MISSION_COUNT, else the next seq
        self.count = 0
        self.tries = 0
        self.deadline = 0.0
        self.mission_key = None
        self.done = {TYPE_MISSION: False, TYPE_FENCE: False}

    def want(self, mission_type: int) -> None:
        if mission_type not in self.queue and mission_type != self.active:
            self.queue.append(mission_type)

    def _send(self, now: float) -> None:
        sysid = self.link.decoder.sysid
        if self.expect is None:
            self.link.send(m.MAVLink_mission_request_list_message(sysid, 1, self.active))
        else:
            self.link.send(m.MAVLink_mission_request_int_message(sysid, 1, self.expect, self.active))
        self.deadline = now + RETRY_S

    def tick(self, now: float) -> None:
        if self.active is None:
            if self.queue and self.link.decoder.sysid is not None:
                self.active, self.expect, self.tries = self.queue.pop(0), None, 0
                self._send(now)
            return
        if now >= self.deadline:
            self.tries += 1
            if self.tries >= TRIES:  # the vehicle does not answer: give up until the next change
                self.active = None
                return
            self._send(now)

    def on_message(self, msg, now: float) -> None:
        t = msg.get_type()
        if t == "MISSION_CURRENT":
            key = (msg.total, getattr(msg, "mission_id", 0))
            if key != self.mission_key:
                self.mission_key = key
                self.want(TYPE_MISSION)
            return
        if self.active is None or getattr(msg, "mission_type", 0) != self.active:
            return
        if getattr(msg, "target_system", VIEW_SYSID) not in (0, VIEW_SYSID):
            return
        if t == "MISSION_COUNT" and self.expect is None:
            self.count, self.expect, self.tries = msg.count, 0, 0
        elif t == "MISSION_ITEM_INT" and msg.seq == self.expect:
            self.expect += 1
            self.tries = 0
        elif t == "MISSION_ACK":  # refused (a vehicle without fences says so)
            self.done[self.active] = True
            self.active = None
            return
        else:
            return
        if self.expect >= self.count:
            ack = m.MAVLink_mission_ack_message(self.link.decoder.sysid, 1, m.MAV_MISSION_ACCEPTED, self.active)
            self.link.send(ack)
            self.link.decoder.handle(ack)  # the decoder keeps a transfer once it sees it accepted
            self.done[self.active] = True
            self.active = None
        else:
            self._send(now)


class LiveLink:
    def __init__(self, url: str, sysid: int | None = None):
        self.url = url
        self.conn = mavutil.mavlink_connection(pymavlink_url(url), source_system=VIEW_SYSID,
                                               source_component=VIEW_COMPID, dialect="common", autoreconnect=True,
                                               retries=0)
        self.decoder = TelemetryDecoder(sysid, bounded=True)
        self.download = MissionDownload(self)
        self.download.want(TYPE_FENCE)
        self.received = 0
        self._rate_requests = 0
        self.last_rx = None
        self.error: str | None = None
        self._stop = threading.Event()
        self._send_lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name="fcuemu-view-reader", daemon=True)

    def start(self) -> "LiveLink":
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self.conn.close()

    def send(self, msg) -> None:
        with self._send_lock:
            try:
                self.conn.mav.send(msg)
            except OSError:
                pass  # a listening link with no peer yet

    def wait_vehicle(self, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not self.error:
            if self.decoder.sysid is not None and self.decoder.latest("pos_ned_m") is not None:
                return True
            time.sleep(0.05)
        return False

    def lost(self) -> str | None:
        """Why the link is gone (a socket error, or a vehicle silent for LOST_S), else None."""
        if self.error:
            return self.error
        if self.last_rx is not None and time.monotonic() - self.last_rx > LOST_S:
            return f"vehicle {self.decoder.sysid} lost: no telemetry for {time.monotonic() - self.last_rx:.0f} s"
        return None

    def _heartbeat(self) -> None:
        self.send(m.MAVLink_heartbeat_message(m.MAV_TYPE_ONBOARD_CONTROLLER, m.MAV_AUTOPILOT_INVALID, 0, 0,
                                              m.MAV_STATE_ACTIVE, 3))
        d = self.decoder
        if d.sysid is not None and self._rate_requests < STREAM_REQUESTS:
            self._rate_requests += 1
            for name, hz in STREAM_HZ.items():
                self.send(m.MAVLink_command_long_message(d.sysid, 1, m.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                                         getattr(m, f"MAVLINK_MSG_ID_{name}"), 1e6 / hz, 0, 0, 0, 0, 0))
        if d.sysid is not None and d.home_lla is None:
            for msg_id in (m.MAVLINK_MSG_ID_HOME_POSITION, m.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN):
                self.send(m.MAVLink_command_long_message(d.sysid, 1, m.MAV_CMD_REQUEST_MESSAGE, 0, msg_id,
                                                         0, 0, 0, 0, 0, 0))

    def _run(self) -> None:
        next_hb = 0.0
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= next_hb:
                next_hb = now + 1.0
                self._heartbeat()
            try:
                msg = self.conn.recv_match(blocking=True, timeout=0.1)
            except (OSError, ValueError) as e:
                self.error = f"{self.url}: {e}"
                return
            now = time.monotonic()
            if msg is not None and msg.get_type() != "BAD_DATA":
                self.decoder.handle(msg)
                if msg.get_srcSystem() == self.decoder.sysid:
                    self.received += 1
                    self.last_rx = now
                    self.download.on_message(msg, now)
            self.download.tick(now)
