"""Link emulation: a telemetry radio (SiK-like) between one MAVLink endpoint and its peer.

`LinkEmulator` is the radio model; a link spec (linkspec.py) configures it, and an emulated
endpoint's transport is wrapped by `EmulatedTransport` (emulated.py), so the endpoint and
everything above it do not know. Two radios sit on the link, the vehicle's ("air") and the
ground's, each with a transmit buffer of `txbuf` bytes that really fills: what is sent
while it is full is dropped, as a radio's serial buffer drops. Each radio sends its buffer
over the air at `baud` bit/s (10 bits a byte), both at once (`duplex=full`) or taking turns
on one channel (`duplex=half`). A frame on the air is lost at random (independent, or in
bursts: a Gilbert-Elliott channel of mean loss `loss` and mean burst length `burst` frames),
may get bit errors (`corrupt`; they fail the MAVLink CRC, or the signature, at the receiver;
with `ecc` a radio repairs a single flipped bit), and arrives `latency` +- `jitter` after
it left, in order. A link can be taken down and up (on command): nothing crosses; radios
(a link with a `baud`) keep buffering what they are given until their buffer is full, as
SiK does out of range, and report their remote as gone; a link without a baud rate (a
network) loses what is sent meanwhile.

Each radio reports RADIO_STATUS as SiK does (from its own system 51 'Q', component 68
'D', unsigned, `radio` Hz): the air radio to the vehicle, the ground radio to the ground
station; rssi / noise in SiK's units, txbuf = free transmit buffer in percent, rxerrors =
frames this radio lost or received damaged, fixed = frames it repaired.

Determinism: the clock is vehicle time (the fcu's `t_us`, through `clock()`), never the
wall clock; every random draw comes from a `random.Random` per direction seeded from the
vehicle seed, the link name and the direction. The same frames at the same vehicle times
meet the same fate at any speed factor. A paused vehicle pauses its radios too.
"""

from __future__ import annotations

import collections
import hashlib
import random
from dataclasses import replace

from .dialect import mavlink
from .linkspec import LinkSpec

RADIO_SYSID, RADIO_COMPID = 51, 68  # SiK: RADIO_SOURCE_SYSTEM 'Q', RADIO_SOURCE_COMPONENT 'D'
BITS_PER_BYTE = 10  # 8N1: start bit, 8 data bits, stop bit
BAD_STATE_RSSI_DROP_DB = 20.0  # a radio in a fade hears its remote this much weaker


def stream_seed(seed: int, link: str, direction: str) -> int:
    return int.from_bytes(hashlib.sha256(f"fcuemu-link/{seed}/{link}/{direction}".encode()).digest()[:8], "little")


def sik_units(dbm: float) -> int:
    """SiK's RSSI / noise register value for a level in dBm (Si1000: dBm ~ value / 1.9 - 127)."""
    return max(0, min(254, int(round((dbm + 127.0) * 1.9))))


class GilbertElliott:
    """Frame loss: independent (burst 1) or a two-state Gilbert channel (good: no loss, bad: all lost).

    Mean loss `loss` and mean burst length `burst` frames: r = P(bad -> good) = 1 / burst,
    p = P(good -> bad) = loss * r / (1 - loss), so the bad state's share is p / (p + r) = loss.
    """

    __slots__ = ("loss", "p", "r", "bad", "rng")

    def __init__(self, loss: float, burst: float, rng: random.Random):
        self.rng = rng
        self.bad = False
        self.set(loss, burst)

    def set(self, loss: float, burst: float) -> None:
        self.loss = loss
        if burst <= 1.0 or loss <= 0.0 or loss >= 1.0:
            self.p = self.r = None
        else:
            self.r = 1.0 / burst
            self.p = min(1.0, loss * self.r / (1.0 - loss))

    @property
    def fading(self) -> bool:
        """In the bad state of a bursty channel (independent losses have no state to show)."""
        return self.bad and self.p is not None

    def lose(self) -> bool:
        if self.p is None:
            self.bad = self.loss > 0.0 and self.rng.random() < self.loss
            return self.bad
        u = self.rng.random()
        if self.bad:
            self.bad = u >= self.r
        else:
            self.bad = u < self.p
        return self.bad


class _Channel:
    __slots__ = ("free_at_us",)

    def __init__(self):
        self.free_at_us = 0


class Direction:
    """One radio's transmit side and the air to the other radio."""

    def __init__(self, name: str, spec: LinkSpec, rng: random.Random, channel: _Channel):
        self.name = name
        self.rng = rng
        self.channel = channel
        self.queue: collections.deque = collections.deque()  # [enqueue time us, frame bytes]
        self.queued = 0
        self.flight: collections.deque = collections.deque()  # (arrival time us, frame bytes)
        self.last_arrival_us = 0
        self.loss = GilbertElliott(spec.loss, spec.burst, rng)
        self.stats = collections.Counter()
        self.configure(spec)

    def configure(self, spec: LinkSpec) -> None:
        self.byte_us = BITS_PER_BYTE * 1e6 / spec.baud if spec.baud else 0.0
        self.capacity = spec.txbuf
        self.latency_us = spec.latency_us
        self.jitter_us = spec.jitter_us
        self.corrupt = spec.corrupt
        self.ecc = spec.ecc
        self.loss.set(spec.loss, spec.burst)

    @property
    def free_pct(self) -> int:
        if not self.byte_us:
            return 100
        return max(0, min(100, int(100 * (self.capacity - self.queued) / self.capacity)))

    def offer(self, frame: bytes, now_us: int, link_down: bool = False) -> bool:
        n = len(frame)
        self.stats["offered"] += 1
        if link_down and not self.byte_us:
            self.stats["lost_down"] += 1  # no radio buffer to wait in: a network partition loses it
            return False
        if self.byte_us and self.queued + n > self.capacity:
            self.stats["dropped_full"] += 1  # the radio's buffer is full: gone, as on a real radio
            return False
        self.queue.append((now_us, frame))
        self.queued += n
        return True

    def head_times(self):
        t_enq, frame = self.queue[0]
        start = max(self.channel.free_at_us, t_enq)
        return start, start + int(len(frame) * self.byte_us)

    def transmit_head(self, end_us: int) -> None:
        """The head frame has left the radio at `end_us`: lost, damaged (or repaired), or in flight."""
        _, frame = self.queue.popleft()
        self.queued -= len(frame)
        self.channel.free_at_us = end_us
        self.stats["sent"] += 1
        if self.loss.lose():
            self.stats["lost"] += 1
            return
        if self.corrupt and self.rng.random() < self.corrupt:
            bits = self.rng.sample(range(len(frame) * 8), self.rng.randint(1, 3))  # distinct bits
            if self.ecc and len(bits) == 1:
                self.stats["fixed"] += 1  # the radio's error correction repairs one flipped bit
            else:
                damaged = bytearray(frame)
                for bit in bits:
                    damaged[bit >> 3] ^= 1 << (bit & 7)
                frame = bytes(damaged)
                self.stats["damaged"] += 1
        delay = self.latency_us
        if self.jitter_us:
            delay += int(round(self.rng.uniform(-self.jitter_us, self.jitter_us)))
        arrival = max(self.last_arrival_us, end_us + max(0, delay))
        self.last_arrival_us = arrival
        self.flight.append((arrival, frame))

    def arrivals(self, now_us: int) -> list:
        out = []
        fl = self.flight
        while fl and fl[0][0] <= now_us:
            out.append(fl.popleft()[1])
        return out


class LinkEmulator:
    """Both directions of one emulated link: `down` = vehicle -> ground, `up` = ground -> vehicle."""

    def __init__(self, name: str, spec: LinkSpec, seed: int, clock):
        self.name = name
        self.spec = spec
        self.clock = clock  # () -> vehicle time, us
        self.seed = seed
        shared = _Channel() if spec.duplex == "half" else None
        self.down = Direction("down", spec, random.Random(stream_seed(seed, name, "down")), shared or _Channel())
        self.up = Direction("up", spec, random.Random(stream_seed(seed, name, "up")), shared or _Channel())
        self.half = shared is not None
        self._last_tx = None
        self.is_down = spec.down
        self.up_at_us = None  # scheduled return of a link taken down for a while
        self.transitions = 0
        self.radio_hz = spec.radio_hz if spec.radio_hz is not None else (1.0 if spec.baud else 0.0)
        self._next_status_us = 0
        self._air_mav = mavlink.MAVLink(None, srcSystem=RADIO_SYSID, srcComponent=RADIO_COMPID)
        self._ground_mav = mavlink.MAVLink(None, srcSystem=RADIO_SYSID, srcComponent=RADIO_COMPID)
        self.inbound = bytearray()  # bytes due at the vehicle, not yet parsed

    # -- control -------------------------------------------------------------------------
    def set_down(self, down: bool, now_us: int, duration_us: int | None = None) -> None:
        if down != self.is_down:
            self.transitions += 1
        if not down and self.is_down:
            for d in (self.down, self.up):
                d.channel.free_at_us = max(d.channel.free_at_us, now_us)
        self.is_down = down
        self.up_at_us = now_us + duration_us if (down and duration_us) else None

    def reconfigure(self, **changes) -> LinkSpec:
        """Change knobs at run time (LinkSpec field names); returns the new spec."""
        spec = replace(self.spec, **changes)
        spec.given = self.spec.given | frozenset(changes)
        if "radio_hz" in changes:
            self.radio_hz = spec.radio_hz or 0.0
        self.spec = spec
        self.down.configure(spec)
        self.up.configure(spec)
        return spec

    # -- the two ends -------------------------------------------------------------------
    def offer_down(self, frame: bytes) -> None:
        self.down.offer(frame, self.clock(), self.is_down)

    def offer_up(self, frames, now_us: int | None = None) -> None:
        now = self.clock() if now_us is None else now_us
        for f in frames:
            self.up.offer(f, now, self.is_down)

    def step(self, now_us: int) -> list:
        """Advance to `now_us`: transmit what has left the radios; returns frames due at the ground.

        Frames due at the vehicle are appended to `inbound`. RADIO_STATUS reports are made
        here: the air radio's into `inbound`, the ground radio's into the returned list.
        """
        if self.is_down and self.up_at_us is not None and now_us >= self.up_at_us:
            self.set_down(False, self.up_at_us)
        if not self.is_down:
            if self.half:
                self._pump_shared(now_us)
            else:
                self._pump(self.down, now_us)
                self._pump(self.up, now_us)
        to_ground = self.down.arrivals(now_us)
        for f in self.up.arrivals(now_us):
            self.inbound += f
        if self.radio_hz > 0 and now_us >= self._next_status_us:
            period = int(1e6 / self.radio_hz)
            self._next_status_us = (now_us if now_us - self._next_status_us > period else self._next_status_us) + period
            self.inbound += self._status(self._air_mav, self.down, self.up)
            to_ground.append(self._status(self._ground_mav, self.up, self.down))
        return to_ground

    @staticmethod
    def _pump(tx: Direction, now_us: int) -> None:
        while tx.queue:
            start, end = tx.head_times()
            if end > now_us:
                break
            tx.transmit_head(end)

    def _pump_shared(self, now_us: int) -> None:
        """Half duplex: one channel; the head frame that can start first goes first, turns taken on a tie."""
        while self.down.queue or self.up.queue:
            best = None
            order = (self.up, self.down) if self._last_tx is self.down else (self.down, self.up)
            for tx in order:
                if tx.queue:
                    start, end = tx.head_times()
                    if best is None or start < best[0]:
                        best = (start, end, tx)
            start, end, tx = best
            if end > now_us:
                break
            tx.transmit_head(end)
            self._last_tx = tx

    def _status(self, mav, tx: Direction, rx: Direction) -> bytes:
        """RADIO_STATUS of the radio that transmits `tx` and receives `rx` (the other radio's `tx`).

        rssi: how this radio hears the other (weaker while `rx` is in a fade, the bad state of a
        bursty channel); remrssi: how the other hears this one; both 0 while the link is down.
        """
        spec = self.spec
        gone = self.is_down
        fade = BAD_STATE_RSSI_DROP_DB
        rssi = 0 if gone else sik_units(spec.rssi_dbm - (fade if rx.loss.fading else 0.0))
        remrssi = 0 if gone else sik_units(spec.rssi_dbm - (fade if tx.loss.fading else 0.0))
        noise = sik_units(spec.noise_dbm)
        remnoise = 0 if gone else noise
        rxerrors = min(65535, rx.stats["lost"] + rx.stats["damaged"])
        fixed = min(65535, rx.stats["fixed"])
        msg = mavlink.MAVLink_radio_status_message(rssi, remrssi, tx.free_pct, noise, remnoise, rxerrors, fixed)
        buf = msg.pack(mav)
        mav.seq = (mav.seq + 1) & 0xFF
        return buf

    def take_inbound(self) -> bytes:
        if not self.inbound:
            return b""
        data = bytes(self.inbound)
        self.inbound.clear()
        return data

    def bulk_room(self) -> int:
        """Bytes a bulk transfer (a parameter list) may queue now and still leave half the buffer free."""
        d = self.down
        if not d.byte_us:
            return 1 << 30
        return max(0, d.capacity // 2 - d.queued)

    def stats(self) -> dict:
        out = {"down": self.is_down, "transitions": self.transitions, "spec": self.spec.describe()}
        for d in (self.down, self.up):
            out[d.name] = {"queued_bytes": d.queued, "txbuf_free_pct": d.free_pct, **dict(d.stats)}
        return out
