"""Link quality from what arrives: packet loss from sequence gaps, message rates, round-trip time. Pure.

Every MAVLink frame carries an 8-bit sequence number that its sender increments per
frame on that link. A gap of g between consecutive frames of one (sysid, compid)
means g frames were lost. A "gap" of 128..255 is a step backwards: a duplicate or a
reordered frame, not a loss. A sender whose sequence never advances (every frame the
same number) makes loss unmeasurable; `stuck` says so instead of inventing a number.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, field

MAX_GAP = 128  # gaps at or above this are steps backwards (duplicates / reordering)


def seq_gap(prev: int, seq: int) -> int:
    """Frames lost between sequence numbers `prev` and `seq` (0 when consecutive or backwards)."""
    gap = (seq - prev - 1) % 256
    return gap if gap < MAX_GAP else 0


@dataclass
class SeqTracker:
    """Loss accounting for one sender."""

    received: int = 0
    lost: int = 0
    backwards: int = 0  # duplicates / reordered frames
    repeats: int = 0  # same number as the frame before
    last: int | None = None

    def feed(self, seq: int) -> int:
        """Account one frame; returns the frames lost just before it."""
        self.received += 1
        if self.last is None:
            self.last = seq
            return 0
        gap = (seq - self.last - 1) % 256
        if seq == self.last:
            self.repeats += 1
            gap = 0
        elif gap >= MAX_GAP:
            self.backwards += 1
            gap = 0
        else:
            self.lost += gap
        self.last = seq
        return gap

    @property
    def stuck(self) -> bool:
        """The sender does not advance its sequence (loss cannot be measured)."""
        return self.received >= 10 and self.repeats > 0.9 * (self.received - 1)

    @property
    def loss_pct(self) -> float | None:
        if self.stuck or self.received == 0:
            return None
        return 100.0 * self.lost / (self.received + self.lost)


def loss_from_sequence(seqs) -> tuple[int, int]:
    """(received, lost) for a list of sequence numbers of one sender."""
    t = SeqTracker()
    for s in seqs:
        t.feed(s)
    return t.received, t.lost


class RateMeter:
    """Per-message-type rates over a sliding window of wall time."""

    def __init__(self, window_s: float = 5.0):
        self.window_s = window_s
        self.times: dict[str, collections.deque] = {}
        self.totals: collections.Counter = collections.Counter()
        self.first_t: float | None = None

    def feed(self, name: str, t: float) -> None:
        if self.first_t is None:
            self.first_t = t
        self.totals[name] += 1
        dq = self.times.get(name)
        if dq is None:
            dq = self.times[name] = collections.deque()
        dq.append(t)
        cutoff = t - self.window_s
        while dq and dq[0] < cutoff:
            dq.popleft()

    def rates(self, now: float) -> dict[str, float]:
        """Hz per message name over the last window (or since the first frame, if shorter)."""
        out = {}
        if self.first_t is None:
            return out
        span = min(self.window_s, max(1e-3, now - self.first_t))
        cutoff = now - span
        for name, dq in self.times.items():
            n = sum(1 for t in dq if t >= cutoff)
            out[name] = n / span
        return out


@dataclass
class RttMeter:
    """Round-trip time from TIMESYNC: we send tc1 = 0, ts1 = our clock (ns); the answer echoes ts1."""

    outstanding: dict = field(default_factory=dict)  # ts1 -> wall time sent
    samples: collections.deque = field(default_factory=lambda: collections.deque(maxlen=50))

    def sent(self, ts1: int, t: float) -> None:
        self.outstanding[ts1] = t
        if len(self.outstanding) > 20:
            for k in sorted(self.outstanding)[:-20]:
                del self.outstanding[k]

    def answer(self, ts1: int, t: float) -> float | None:
        t0 = self.outstanding.pop(ts1, None)
        if t0 is None:
            return None
        rtt = t - t0
        self.samples.append(rtt)
        return rtt

    @property
    def last_s(self) -> float | None:
        return self.samples[-1] if self.samples else None

    def summary(self) -> dict | None:
        if not self.samples:
            return None
        s = sorted(self.samples)
        return {"last_ms": 1e3 * self.samples[-1], "min_ms": 1e3 * s[0], "median_ms": 1e3 * s[len(s) // 2],
                "max_ms": 1e3 * s[-1], "samples": len(s)}


class ClockRate:
    """How fast the vehicle's clock (time_boot_ms) runs against ours: 1.0 for a real vehicle,
    the speed factor for a simulated one. Used to send heartbeats at 1 Hz of vehicle time."""

    def __init__(self, min_span_s: float = 0.5):
        self.min_span_s = min_span_s
        self.ref: tuple[float, float] | None = None  # (wall s, vehicle s)
        self.prev: tuple[float, float] | None = None
        self.rate: float | None = None

    def feed(self, wall_s: float, vehicle_s: float) -> None:
        if self.prev is not None and vehicle_s < self.prev[1] - 1.0:  # vehicle rebooted
            self.ref = None
            self.rate = None
        self.prev = (wall_s, vehicle_s)
        if self.ref is None:
            self.ref = (wall_s, vehicle_s)
            return
        dw = wall_s - self.ref[0]
        if dw >= self.min_span_s:
            r = (vehicle_s - self.ref[1]) / dw
            self.rate = r if self.rate is None else 0.5 * self.rate + 0.5 * r
            self.ref = (wall_s, vehicle_s)
