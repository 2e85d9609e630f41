"""The connection: one MAVLink 2 link to the vehicles, the `Link` the protocol clients and commands use.

`Link` owns the transport and the pymavlink codec and folds every frame received into the
per-vehicle `VehicleState` (state.py) under one condition variable, `cond`, offering it to the
subscriptions. Its parts, one module each:

- receiver.py: the thread blocked in select() until a frame arrives or a timer is due;
- keepalive.py: what it sends on its own (heartbeats, the discovery request, TIMESYNC);
- signing.py: MAVLink 2 signing (pymavlink signs and checks) and the probe for a new key;
- waiting.py: subscriptions, `wait_for`, `ask`, `collect_texts`, `check_alive`;
- discovery.py: which systems are vehicles, which one is the target;
- stats.py: what the link counts (loss, rates, round trip, the vehicle's clock, RADIO_STATUS);
- tlog.py: the session's .tlog of every frame in and out.
"""

from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"  # MAVLink 2, also for any pymavlink.mavutil imported later

import threading
import time

from pymavlink.dialects.v20 import common as mavlink

from . import discovery, waiting
from .errors import LinkError
from .keepalive import KeepAlive
from .receiver import Receiver
from .signing import LinkSigning
from .state import VehicleState
from .stats import LinkStats
from .tlog import SessionTlog
from .transport import open_transport
from .waiting import Subscription, Subscriptions

GCS_SYSID = 255
GCS_COMPID = 190  # MAV_COMP_ID_MISSIONPLANNER, what QGroundControl uses


class Link:
    def __init__(self, url: str, *, baud: int | None = None, source_system: int = GCS_SYSID,
                 source_component: int = GCS_COMPID, tlog_path: str | None = None, signing_key: bytes | None = None):
        self.url = url
        self.transport = open_transport(url, baud)
        self.mav = mavlink.MAVLink(self.transport, srcSystem=source_system, srcComponent=source_component)
        self.mav.robust_parsing = True
        self.source_system = source_system
        self.source_component = source_component
        self.tlog = SessionTlog(tlog_path, self.mav) if tlog_path else None
        self.cond = threading.Condition()
        self.vehicles: dict[int, VehicleState] = {}
        self.traffic: dict[int, float] = {}  # sysid -> last time any compid-1 frame arrived
        self.target: int | None = None
        self.stats = LinkStats()
        self.text_listeners: list = []  # callables(sysid, StatusText), called in the receiver thread
        self.error: str | None = None
        self._send_lock = threading.Lock()
        self.signing = LinkSigning(self.mav, self._send_lock, self.cond, source_system)
        self.subscriptions = Subscriptions(self.cond)
        self.keepalive = KeepAlive(self)
        self.receiver = Receiver(self.transport, on_data=self._received, due=self.keepalive.due,
                                 on_due=self.keepalive.run_due, on_error=self._fail)
        if signing_key:
            self.set_signing(signing_key)
        self.receiver.start()

    # -- sending -------------------------------------------------------------------------
    def send(self, msg) -> None:
        with self._send_lock:
            try:
                self.mav.send(msg)
            except (OSError, ValueError) as e:
                self.error = f"send failed: {e}"
                raise LinkError(self.error) from None
            self.stats.tx_frames += 1

    def send_packed(self, msg) -> bytes:
        """Send `msg` and return its bytes as sent (signed or not), e.g. to send the very same frame again."""
        with self._send_lock:
            buf = msg.pack(self.mav)
            self.mav.seq = (self.mav.seq + 1) % 256
            self._write(buf)
            self.stats.tx_frames += 1
        return buf

    def send_bytes(self, buf: bytes) -> None:
        with self._send_lock:
            self._write(buf)

    def _write(self, buf: bytes) -> None:
        try:
            self.transport.send(buf)
        except (OSError, ValueError) as e:
            self.error = f"send failed: {e}"
            raise LinkError(self.error) from None
        if self.tlog is not None:
            self.tlog.sent(buf)

    # -- signing (signing.py) ------------------------------------------------------------
    def set_signing(self, key: bytes | None, link_id: int = 0) -> None:
        """Sign with `key` from now on (None: stop signing)."""
        self.signing.set_key(key, link_id)

    def start_probe(self, key: bytes | None) -> None:
        """Watch for frames signed with `key` (without using it yet): `probe_ok` turns True at the first one."""
        self.signing.start_probe(key)

    @property
    def signing_key(self) -> bytes | None:
        return self.signing.key

    @property
    def probe_ok(self) -> bool:
        return self.signing.probe_ok

    @property
    def signed_from_vehicle(self) -> int:
        return self.signing.signed_from_vehicle

    @property
    def unsigned_from_vehicle(self) -> int:
        return self.signing.unsigned_from_vehicle

    # -- lifecycle -----------------------------------------------------------------------
    def close(self) -> None:
        if self.receiver.stopping:
            return
        self.receiver.stop()
        try:
            self.transport.close()
        except OSError:
            pass
        self.receiver.close()
        if self.tlog is not None:
            self.tlog.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def wake(self) -> None:
        """Make the receiver thread re-plan its timers now (e.g. after a period changed)."""
        self.receiver.wake()

    def timesync_now(self) -> None:
        """Send a TIMESYNC at once (a fresh round-trip time)."""
        self.keepalive.timesync_now()

    @property
    def timesync_period_s(self) -> float:
        return self.keepalive.timesync_period_s

    @timesync_period_s.setter
    def timesync_period_s(self, period_s: float) -> None:
        self.keepalive.timesync_period_s = period_s

    # -- receiving (in the receiver thread) ----------------------------------------------
    def _received(self, data: bytes) -> None:
        self.stats.rx_bytes += len(data)
        try:
            msgs = self.mav.parse_buffer(data) or []
        except mavlink.MAVError:
            self.stats.rx_bad += 1
            msgs = []
        if msgs:
            self._dispatch(msgs)

    def _fail(self, text: str) -> None:
        with self.cond:
            self.error = text
            self.cond.notify_all()

    def _dispatch(self, msgs) -> None:
        now = time.monotonic()
        wall = time.time()
        texts = []
        with self.cond:
            for m in msgs:
                t = m.get_type()
                if t == "BAD_DATA":
                    if m.reason == "Invalid signature":  # refused by signing (counted by pymavlink)
                        self.signing.probe(m.data)
                    else:
                        self.stats.rx_bad += 1
                    continue
                self.signing.probe(m.get_msgbuf())
                self.stats.rx_frames += 1
                if self.tlog is not None:
                    self.tlog.received(m.get_msgbuf(), int(wall * 1e6))
                src = (m.get_srcSystem(), m.get_srcComponent())
                if src[0] == self.source_system and src[1] == self.source_component:
                    continue  # our own frames echoed back (a broadcast or a router)
                self.stats.heard(m, t, src, now, rated=src[0] == self.target or self.target is None)
                if t == "HEARTBEAT" and discovery.is_vehicle_heartbeat(m) and src[0] not in self.vehicles:
                    self.vehicles[src[0]] = VehicleState(src[0], src[1])
                if src[1] == 1 or src[0] in self.vehicles:
                    self.traffic[src[0]] = now
                v = self.vehicles.get(src[0])
                if v is not None and src[1] == v.compid:
                    if src[0] == self.target:
                        self.signing.count_from_vehicle(m)
                    st = v.update(m, now)
                    if st is not None:
                        texts.append((src[0], st))
                    if src[0] == self.target:
                        self.stats.vehicle_time(m, t, now)
                self.subscriptions.offer(m)
            self.cond.notify_all()
        for sysid, st in texts:
            for cb in list(self.text_listeners):
                try:
                    cb(sysid, st)
                except Exception:
                    pass

    # -- subscriptions and waiting (waiting.py) ------------------------------------------
    def subscribe(self, types=None, sysid: int | None = None) -> Subscription:
        return self.subscriptions.add(types, sysid)

    def wait_for(self, predicate, timeout: float, check_alive: bool = True, min_interval_s: float = 0.0):
        """Block until predicate() is truthy (evaluated under the lock) or `timeout` passes; see waiting.wait_for."""
        return waiting.wait_for(self, predicate, timeout, check_alive, min_interval_s)

    def ask(self, sub: Subscription, send, accept, tries: int, per_try_s: float, on_silence=None):
        """Request and answer with retries; see waiting.ask."""
        return waiting.ask(self, sub, send, accept, tries, per_try_s, on_silence)

    def collect_texts(self, sysid: int | None = None):
        """(list, stop): the STATUSTEXTs vehicle `sysid` (default: the target) sends until `stop()`."""
        return waiting.collect_texts(self, sysid)

    def check_alive(self) -> None:
        """Raise VehicleLost when the target's heartbeats have stopped."""
        waiting.check_alive(self)

    # -- discovery (discovery.py) --------------------------------------------------------
    def wait_vehicle(self, sysid: int | None, timeout: float) -> VehicleState:
        """The vehicle to talk to: `sysid`, or the only one on the link. Raises NoVehicle."""
        return discovery.wait_vehicle(self, sysid, timeout)

    def describe_vehicles(self, sysids=None) -> list[dict]:
        return discovery.describe_vehicles(self, sysids)

    def set_target(self, sysid: int) -> None:
        self.target = sysid
        self.timesync_now()  # a first round trip at once: status shows it without waiting

    # -- the state and the statistics ------------------------------------------------------
    @property
    def vehicle(self) -> VehicleState:
        return self.vehicles[self.target]

    def snapshot(self) -> dict:
        with self.cond:
            return self.vehicle.snapshot(time.monotonic())

    def link_snapshot(self) -> dict:
        """Link quality seen from here, for the target vehicle."""
        now = time.monotonic()
        with self.cond:
            out = {"url": self.url, **self.stats.quality(now, self.vehicles.get(self.target)),
                   "signing": self.signing.snapshot()}
            out.update(self.stats.radio_and_rates(now))
            return out

    @property
    def seq(self) -> dict:
        return self.stats.seq

    @property
    def rates(self):
        return self.stats.rates

    @property
    def rtt(self):
        return self.stats.rtt

    @property
    def rx_bytes(self) -> int:
        return self.stats.rx_bytes

    @property
    def radio(self):
        return self.stats.radio
