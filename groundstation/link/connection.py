"""The connection: one MAVLink 2 link, a receiver thread, vehicle discovery, the session tlog.

The receiver thread blocks in select() on the link's file descriptor (and a wake-up
pipe) until a frame arrives or the next timer is due: heartbeats (1 Hz of the
vehicle's clock, so a sped-up simulated vehicle still hears its GCS in time) and
TIMESYNC probes (1 Hz wall) for the round-trip time. Nothing polls.

MAVLink 2 signing (`signing_key`): pymavlink signs what we send and checks what arrives;
frames with a bad signature (wrong key, or a replayed timestamp) are dropped and counted,
unsigned ones are let in and counted (a radio's RADIO_STATUS is never signed). The
latest RADIO_STATUS heard (a telemetry radio's, from any system) is kept for `gcs link`.

Everything received updates the per-vehicle `VehicleState` under one condition
variable (`wait_for` waits on it) and is offered to subscriptions (`subscribe`),
which the protocol clients use to read answers. Every frame in or out is written to
the session's .tlog (pymavlink's format: 8-byte big-endian unix time in microseconds,
then the frame), readable by mavlogdump.
"""

from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"  # MAVLink 2, also for any pymavlink.mavutil imported later

import queue
import select
import threading
import time
import types

from pymavlink.dialects.v20 import common as mavlink

from fcuemu.iolib.signing import check_signature_keeping_streams, fingerprint, timestamp_now
from fcuemu.iolib.tlog import TlogWriter

from .meters import ClockRate, RateMeter, RttMeter, SeqTracker
from .state import VehicleState
from .transport import TransportError, open_transport

GCS_SYSID = 255
GCS_COMPID = 190  # MAV_COMP_ID_MISSIONPLANNER, what QGroundControl uses
VEHICLE_LOST_S = 5.0  # no heartbeat for this long: the vehicle is gone
DISCOVERY_EXTRA_S = 0.3  # after the first vehicle, listen this long for others
TIMESYNC_PERIOD_S = 1.0
HEARTBEAT_MIN_PERIOD_S = 0.1


LinkError = TransportError  # the link could not be opened, or broke


class NoVehicle(RuntimeError):
    """No (unique) vehicle on the link."""

    def __init__(self, message: str, vehicles=()):
        super().__init__(message)
        self.vehicles = list(vehicles)


class VehicleLost(RuntimeError):
    pass


class Subscription:
    """Messages of some types (from one system, if given), queued for a protocol client."""

    def __init__(self, link: "Link", types, sysid: int | None):
        self.link = link
        self.types = frozenset(types) if types else None
        self.sysid = sysid
        self.q: "queue.Queue" = queue.Queue()

    def matches(self, msg) -> bool:
        return (self.types is None or msg.get_type() in self.types) and \
            (self.sysid is None or msg.get_srcSystem() == self.sysid)

    def get(self, timeout: float):
        """The next message, or None after `timeout` seconds."""
        try:
            return self.q.get(timeout=max(0.0, timeout))
        except queue.Empty:
            return None

    def close(self) -> None:
        self.link._unsubscribe(self)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class Link:
    def __init__(self, url: str, *, baud: int | None = None, source_system: int = GCS_SYSID,
                 source_component: int = GCS_COMPID, tlog_path: str | None = None, signing_key: bytes | None = None):
        self.url = url
        self.transport = open_transport(url, baud)
        self.mav = mavlink.MAVLink(self.transport, srcSystem=source_system, srcComponent=source_component)
        self.mav.robust_parsing = True
        self.source_system = source_system
        self.source_component = source_component
        self.tlog = TlogWriter(tlog_path) if tlog_path else None
        if self.tlog is not None:
            self.mav.set_send_callback(self._on_sent)
        self.cond = threading.Condition()
        self.vehicles: dict[int, VehicleState] = {}
        self.traffic: dict[int, float] = {}  # sysid -> last time any compid-1 frame arrived
        self.target: int | None = None
        self.seq: dict[tuple, SeqTracker] = {}
        self.rates = RateMeter(5.0)
        self.rtt = RttMeter()
        self.clock = ClockRate()
        self.rx_bytes = 0
        self.rx_frames = 0
        self.rx_bad = 0
        self.tx_frames = 0
        self.radio = None  # the latest RADIO_STATUS heard: (monotonic time, (sysid, compid), message)
        self.signed_from_vehicle = 0  # frames from the target with a good signature
        self.unsigned_from_vehicle = 0
        self.signing_key: bytes | None = None
        self._badsig_seen = 0
        self._probe = None  # a pymavlink codec holding a candidate key (gcs signing setup)
        self.probe_ok = False
        self.started = time.monotonic()
        self.text_listeners: list = []  # callables(sysid, StatusText), called in the receiver thread
        self.error: str | None = None
        self.heartbeats_enabled = True
        self.timesync_period_s = TIMESYNC_PERIOD_S
        self._subs: list[Subscription] = []
        self._send_lock = threading.Lock()
        self._stop = False
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_r, False)
        self._next_hb = 0.0
        self._next_ts = time.monotonic() + 0.05
        if signing_key:
            self.set_signing(signing_key)
        self._thread = threading.Thread(target=self._run, name="gcs-link", daemon=True)
        self._thread.start()

    # -- signing --------------------------------------------------------------------------
    def set_signing(self, key: bytes | None, link_id: int = 0) -> None:
        """Sign with `key` from now on (None: stop signing), as pymavlink's mavfile.setup_signing does."""
        with self._send_lock:
            s = self.mav.signing
            if key is None:
                s.secret_key = None
                s.sign_outgoing = False
                s.allow_unsigned_callback = None
                self.signing_key = None
                return
            s.secret_key = bytes(key)
            s.sign_outgoing = True
            s.link_id = link_id
            s.timestamp = max(s.timestamp, timestamp_now())
            s.allow_unsigned_callback = self._allow_unsigned
            self._badsig_seen = s.badsig_count
            if "check_signature" not in vars(self.mav):
                self.mav.check_signature = types.MethodType(check_signature_keeping_streams, self.mav)
            self.signing_key = bytes(key)

    def _allow_unsigned(self, mav, msg_id: int) -> bool:
        s = mav.signing
        if s.badsig_count != self._badsig_seen:  # a signature that failed: wrong key or a replay
            self._badsig_seen = s.badsig_count
            return False
        return True  # unsigned: let in (and counted by pymavlink)

    def start_probe(self, key: bytes | None) -> None:
        """Watch for frames signed with `key` (without using it yet): `probe_ok` turns True at the first one."""
        with self.cond:
            self.probe_ok = False
            if key is None:
                self._probe = None
                return
            p = mavlink.MAVLink(None)
            p.signing.secret_key = bytes(key)
            p.signing.allow_unsigned_callback = None  # anything not signed with `key` fails to decode
            self._probe = p

    def _probe_frame(self, buf) -> None:
        try:
            msg = self._probe.decode(bytearray(buf))
        except mavlink.MAVError:
            return
        if getattr(msg, "_signed", False) and msg.get_srcSystem() != self.source_system:
            self.probe_ok = True
            self._probe = None

    def signing_snapshot(self) -> dict:
        s = self.mav.signing
        return {"enabled": self.signing_key is not None, "fingerprint": fingerprint(self.signing_key),
                "signed_ok": s.goodsig_count, "rejected": s.reject_count, "unsigned": s.unsigned_count,
                "signed_from_vehicle": self.signed_from_vehicle, "unsigned_from_vehicle": self.unsigned_from_vehicle}

    def send_packed(self, msg) -> bytes:
        """Send `msg` and return its bytes as sent (signed or not), e.g. to send the very same frame again."""
        with self._send_lock:
            buf = msg.pack(self.mav)
            self.mav.seq = (self.mav.seq + 1) % 256
            self._write(buf)
            self.tx_frames += 1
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
            self.tlog.write(buf)

    # -- lifecycle -----------------------------------------------------------------------
    def close(self) -> None:
        if self._stop:
            return
        self._stop = True
        try:
            os.write(self._wake_w, b"x")
        except OSError:
            pass
        self._thread.join(timeout=2.0)
        try:
            self.transport.close()
        except OSError:
            pass
        os.close(self._wake_r)
        os.close(self._wake_w)
        if self.tlog is not None:
            self.tlog.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # -- sending -------------------------------------------------------------------------
    def send(self, msg) -> None:
        with self._send_lock:
            try:
                self.mav.send(msg)
            except (OSError, ValueError) as e:
                self.error = f"send failed: {e}"
                raise LinkError(self.error) from None
            self.tx_frames += 1

    def _on_sent(self, msg, *args, **kwargs) -> None:
        self.tlog.write(msg.get_msgbuf())

    def send_heartbeat(self) -> None:
        self.send(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                                    mavlink.MAV_STATE_ACTIVE, 3))

    def send_timesync(self) -> None:
        ts1 = time.monotonic_ns()
        self.rtt.sent(ts1, time.monotonic())
        self.send(mavlink.MAVLink_timesync_message(0, ts1))

    def heartbeat_period(self) -> float:
        r = self.clock.rate
        if r is None or r <= 1.0:
            return 1.0
        return max(HEARTBEAT_MIN_PERIOD_S, 1.0 / r)

    def wake(self) -> None:
        """Make the receiver thread re-plan its timers now (e.g. after a period changed)."""
        try:
            os.write(self._wake_w, b"x")
        except OSError:
            pass

    # -- receiving -----------------------------------------------------------------------
    def _run(self) -> None:
        while not self._stop:
            now = time.monotonic()
            due = min(self._next_hb if self.heartbeats_enabled else now + 3600, self._next_ts)
            try:
                fd = self.transport.fileno()
                ready, _, _ = select.select([self._wake_r, fd], [], [], max(0.0, due - now))
            except (OSError, ValueError) as e:
                if self._stop:
                    return
                self._fail(f"link error: {e}")
                return
            if self._stop:
                return
            if self._wake_r in ready:
                try:
                    os.read(self._wake_r, 4096)
                except OSError:
                    pass
            if fd in ready:
                try:
                    self._read()
                except Exception as e:  # a broken socket / unplugged serial adapter
                    if self._stop:
                        return
                    self._fail(f"link error: {e}")
                    return
            now = time.monotonic()
            try:
                if self.heartbeats_enabled and now >= self._next_hb:
                    self._next_hb = now + self.heartbeat_period()
                    self.send_heartbeat()
                    if not self.vehicles:
                        # Ask whoever listens for a HEARTBEAT now (MAV_CMD_REQUEST_MESSAGE, broadcast), so
                        # discovery takes a round trip instead of up to a heartbeat period.
                        self._next_hb = now + min(0.25, self.heartbeat_period())
                        self.send(mavlink.MAVLink_command_long_message(
                            0, 0, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, float(mavlink.MAVLINK_MSG_ID_HEARTBEAT),
                            0, 0, 0, 0, 0, 0))
                if now >= self._next_ts:
                    self._next_ts = now + self.timesync_period_s
                    if self.target is not None:
                        self.send_timesync()
            except LinkError:
                pass

    def _fail(self, text: str) -> None:
        with self.cond:
            self.error = text
            self.cond.notify_all()

    def _read(self) -> None:
        data = self.transport.recv()
        if not data:
            return
        self.rx_bytes += len(data)
        try:
            msgs = self.mav.parse_buffer(data) or []
        except mavlink.MAVError:
            self.rx_bad += 1
            msgs = []
        if msgs:
            self._dispatch(msgs)

    def _dispatch(self, msgs) -> None:
        now = time.monotonic()
        wall = time.time()
        texts = []
        with self.cond:
            for m in msgs:
                t = m.get_type()
                if t == "BAD_DATA":
                    if m.reason == "Invalid signature":  # refused by signing (counted by pymavlink)
                        if self._probe is not None:
                            self._probe_frame(m.data)
                    else:
                        self.rx_bad += 1
                    continue
                if self._probe is not None:
                    self._probe_frame(m.get_msgbuf())
                self.rx_frames += 1
                if self.tlog is not None:
                    self.tlog.write(m.get_msgbuf(), int(wall * 1e6))
                src = (m.get_srcSystem(), m.get_srcComponent())
                if src[0] == self.source_system and src[1] == self.source_component:
                    continue  # our own frames echoed back (a broadcast or a router)
                if t == "RADIO_STATUS":
                    self.radio = (now, src, m)
                tr = self.seq.get(src)
                if tr is None:
                    tr = self.seq[src] = SeqTracker()
                tr.feed(m.get_seq())
                if src[0] == self.target or self.target is None:
                    self.rates.feed(t, now)
                if t == "HEARTBEAT" and self._is_vehicle_heartbeat(m) and src[0] not in self.vehicles:
                    self.vehicles[src[0]] = VehicleState(src[0], src[1])
                if src[1] == 1 or src[0] in self.vehicles:
                    self.traffic[src[0]] = now
                v = self.vehicles.get(src[0])
                if src[0] == self.target and self.signing_key is not None and v is not None and src[1] == v.compid:
                    if getattr(m, "_signed", False):
                        self.signed_from_vehicle += 1
                    else:
                        self.unsigned_from_vehicle += 1
                if v is not None and src[1] == v.compid:
                    st = v.update(m, now)
                    if st is not None:
                        texts.append((src[0], st))
                    if src[0] == self.target:
                        tb = getattr(m, "time_boot_ms", None)
                        if tb is not None and t in ("ATTITUDE", "SYSTEM_TIME", "GLOBAL_POSITION_INT"):
                            self.clock.feed(now, tb * 1e-3)
                if t == "TIMESYNC" and m.tc1 != 0:
                    self.rtt.answer(m.ts1, now)
                for s in self._subs:
                    if s.matches(m):
                        s.q.put(m)
            self.cond.notify_all()
        for sysid, st in texts:
            for cb in list(self.text_listeners):
                try:
                    cb(sysid, st)
                except Exception:
                    pass

    @staticmethod
    def _is_vehicle_heartbeat(m) -> bool:
        if m.type in (mavlink.MAV_TYPE_GCS, mavlink.MAV_TYPE_GIMBAL, mavlink.MAV_TYPE_ADSB,
                      mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_TYPE_CAMERA):
            return False
        return m.autopilot != mavlink.MAV_AUTOPILOT_INVALID

    # -- subscriptions and waiting -------------------------------------------------------------
    def subscribe(self, types=None, sysid: int | None = None) -> Subscription:
        s = Subscription(self, types, sysid)
        with self.cond:
            self._subs.append(s)
        return s

    def _unsubscribe(self, s: Subscription) -> None:
        with self.cond:
            if s in self._subs:
                self._subs.remove(s)

    def wait_for(self, predicate, timeout: float, check_alive: bool = True, min_interval_s: float = 0.0):
        """Block until predicate() is truthy (evaluated under the lock) or `timeout` passes.
        Returns the predicate's value (falsy on timeout). Raises VehicleLost / LinkError.
        `min_interval_s` spaces evaluations of a costly predicate (telemetry may come at 100s of Hz)."""
        deadline = time.monotonic() + timeout
        with self.cond:
            while True:
                v = predicate()
                if v:
                    return v
                if self.error:
                    raise LinkError(self.error)
                if check_alive:
                    self.check_alive()
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return v
                if min_interval_s > 0:
                    # sleep without the lock, so the receiver keeps going, then wait for news
                    self.cond.release()
                    try:
                        time.sleep(min(min_interval_s, remaining))
                    finally:
                        self.cond.acquire()
                    remaining = deadline - time.monotonic()
                    if remaining <= 0:
                        continue
                self.cond.wait(min(remaining, 0.5))

    def ask(self, sub: "Subscription", send, accept, tries: int, per_try_s: float, on_silence=None):
        """Request and answer with retries, as every MAVLink micro-protocol does it: `send()`, then
        hand each message `sub` delivers to `accept`, whose first non-None result is the answer; after
        `per_try_s` without one, send again, `tries` times in all. `on_silence()`, called after each
        unanswered try, may return True to stop early. None when nothing answered; a lost link
        raises (check_alive); `accept` raises for a refusal."""
        for _ in range(tries):
            send()
            deadline = time.monotonic() + per_try_s
            while True:
                m = sub.get(deadline - time.monotonic())
                if m is None:
                    self.check_alive()
                    break
                result = accept(m)
                if result is not None:
                    return result
            if on_silence is not None and on_silence():
                break
        return None

    def collect_texts(self, sysid: int | None = None):
        """(list, stop): the STATUSTEXTs (StatusText) vehicle `sysid` (default: the target) sends
        from now until `stop()` is called, in order; PX4 explains a refusal that way."""
        sysid = self.target if sysid is None else sysid
        texts: list = []
        lock = threading.Lock()

        def on_text(src, st):
            if src == sysid:
                with lock:
                    texts.append(st)

        self.text_listeners.append(on_text)
        return texts, lambda: self.text_listeners.remove(on_text)

    def check_alive(self) -> None:
        v = self.vehicles.get(self.target) if self.target is not None else None
        if v is not None and v.last_heartbeat_t is not None:
            age = time.monotonic() - v.last_heartbeat_t
            if age > VEHICLE_LOST_S:
                raise VehicleLost(f"vehicle {self.target} lost: no heartbeat for {age:.1f} s")

    # -- discovery -----------------------------------------------------------------------
    def wait_vehicle(self, sysid: int | None, timeout: float) -> VehicleState:
        """The vehicle to talk to: `sysid`, or the only one on the link. Raises NoVehicle."""
        deadline = time.monotonic() + timeout
        if sysid is not None:
            ok = self.wait_for(lambda: sysid in self.vehicles, timeout, check_alive=False)
            if not ok:
                others = sorted(self.vehicles)
                extra = f" (heard: {', '.join(map(str, others))})" if others else ""
                raise NoVehicle(f"no vehicle with system id {sysid} on {self.url} within {timeout:g} s{extra}",
                                self.describe_vehicles())
            self._set_target(sysid)
            return self.vehicles[sysid]
        if not self.wait_for(lambda: bool(self.vehicles), timeout, check_alive=False):
            raise NoVehicle(f"no vehicle heard on {self.url} within {timeout:g} s (is it running and sending "
                            "to this address? a udpout: link needs the vehicle listening)")
        t_end = min(deadline, time.monotonic() + DISCOVERY_EXTRA_S)
        self.wait_for(lambda: False, max(0.0, t_end - time.monotonic()), check_alive=False)
        with self.cond:
            candidates = sorted(set(self.vehicles) | {s for s, t in self.traffic.items() if s != self.source_system})
        if len(candidates) > 1:
            # Give the others a moment to show their heartbeats, for a useful listing.
            self.wait_for(lambda: all(c in self.vehicles for c in candidates),
                          max(0.0, min(1.5, deadline - time.monotonic())), check_alive=False)
            raise NoVehicle(f"{len(candidates)} systems on {self.url}; choose one with --sysid",
                            self.describe_vehicles(candidates))
        self._set_target(candidates[0])
        return self.vehicles[self.target]

    def _set_target(self, sysid: int) -> None:
        self.target = sysid
        self._next_ts = 0.0  # a first TIMESYNC at once: status shows the round trip without waiting
        self.wake()

    def describe_vehicles(self, sysids=None) -> list[dict]:
        with self.cond:
            out = []
            for s in sorted(sysids if sysids is not None else self.vehicles):
                v = self.vehicles.get(s)
                if v is None:
                    out.append({"sysid": s})
                    continue
                snap = v.snapshot(time.monotonic())
                out.append({k: snap.get(k) for k in ("sysid", "compid", "autopilot", "vehicle_type", "mode", "armed")})
            return out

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
            out = {"url": self.url, "rx_frames": self.rx_frames, "rx_bad": self.rx_bad, "tx_frames": self.tx_frames,
                   "rx_bytes": self.rx_bytes, "uptime_s": round(now - self.started, 3)}
            v = self.vehicles.get(self.target)
            if v is not None:
                tr = self.seq.get((v.sysid, v.compid))
                if tr is not None:
                    out["received"] = tr.received
                    out["lost"] = tr.lost
                    out["loss_pct"] = tr.loss_pct
                    out["seq_stuck"] = tr.stuck
                    out["backwards"] = tr.backwards
                if v.last_heartbeat_t is not None:
                    out["heartbeat_age_s"] = round(now - v.last_heartbeat_t, 3)
            rtt = self.rtt.summary()
            out["rtt"] = rtt
            out["rtt_ms"] = rtt["last_ms"] if rtt else None
            out["vehicle_clock_rate"] = round(self.clock.rate, 3) if self.clock.rate else None
            out["signing"] = self.signing_snapshot()
            if self.radio is not None:
                t, src, r = self.radio
                out["radio"] = {"sysid": src[0], "compid": src[1], "age_s": round(now - t, 3), "rssi": r.rssi,
                                "remrssi": r.remrssi, "txbuf_pct": r.txbuf, "noise": r.noise, "remnoise": r.remnoise,
                                "rxerrors": r.rxerrors, "fixed": r.fixed}
            else:
                out["radio"] = None
            out["rates_hz"] = {k: round(r, 2) for k, r in sorted(self.rates.rates(now).items())}
            return out
