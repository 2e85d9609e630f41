"""What one link counts: frames and bytes each way, sequence gaps per source, message rates,
the round-trip time, the vehicle's clock rate and the latest RADIO_STATUS heard (a telemetry
radio's, from any system); and the link-quality part of `Link.link_snapshot()`.

Updated by the receiver thread under the link's condition variable, read under it. The meters
themselves are pure (meters.py).
"""

from __future__ import annotations

import time

from .meters import ClockRate, RateMeter, RttMeter, SeqTracker

RATE_WINDOW_S = 5.0
CLOCK_MESSAGES = ("ATTITUDE", "SYSTEM_TIME", "GLOBAL_POSITION_INT")  # their time_boot_ms paces the vehicle's clock


class LinkStats:
    def __init__(self):
        self.seq: dict[tuple, SeqTracker] = {}
        self.rates = RateMeter(RATE_WINDOW_S)
        self.rtt = RttMeter()
        self.clock = ClockRate()
        self.rx_bytes = 0
        self.rx_frames = 0
        self.rx_bad = 0
        self.tx_frames = 0
        self.radio = None  # the latest RADIO_STATUS heard: (monotonic time, (sysid, compid), message)
        self.started = time.monotonic()

    def heard(self, msg, msg_type: str, src: tuple, now: float, rated: bool) -> None:
        """A frame from another system or component than ours; `rated`: it counts for the message rates."""
        if msg_type == "RADIO_STATUS":
            self.radio = (now, src, msg)
        tr = self.seq.get(src)
        if tr is None:
            tr = self.seq[src] = SeqTracker()
        tr.feed(msg.get_seq())
        if rated:
            self.rates.feed(msg_type, now)
        if msg_type == "TIMESYNC" and msg.tc1 != 0:
            self.rtt.answer(msg.ts1, now)

    def vehicle_time(self, msg, msg_type: str, now: float) -> None:
        """A frame from the target vehicle: its time_boot_ms, if it has one, for the vehicle's clock rate."""
        tb = getattr(msg, "time_boot_ms", None)
        if tb is not None and msg_type in CLOCK_MESSAGES:
            self.clock.feed(now, tb * 1e-3)

    def quality(self, now: float, vehicle) -> dict:
        """Counters, loss from the vehicle's sequence numbers, heartbeat age, round trip, clock rate."""
        out = {"rx_frames": self.rx_frames, "rx_bad": self.rx_bad, "tx_frames": self.tx_frames,
               "rx_bytes": self.rx_bytes, "uptime_s": round(now - self.started, 3)}
        if vehicle is not None:
            tr = self.seq.get((vehicle.sysid, vehicle.compid))
            if tr is not None:
                out["received"] = tr.received
                out["lost"] = tr.lost
                out["loss_pct"] = tr.loss_pct
                out["seq_stuck"] = tr.stuck
                out["backwards"] = tr.backwards
            if vehicle.last_heartbeat_t is not None:
                out["heartbeat_age_s"] = round(now - vehicle.last_heartbeat_t, 3)
        rtt = self.rtt.summary()
        out["rtt"] = rtt
        out["rtt_ms"] = rtt["last_ms"] if rtt else None
        out["vehicle_clock_rate"] = round(self.clock.rate, 3) if self.clock.rate else None
        return out

    def radio_and_rates(self, now: float) -> dict:
        """The latest RADIO_STATUS (None if none was heard) and the message rates."""
        if self.radio is not None:
            t, src, r = self.radio
            radio = {"sysid": src[0], "compid": src[1], "age_s": round(now - t, 3), "rssi": r.rssi,
                     "remrssi": r.remrssi, "txbuf_pct": r.txbuf, "noise": r.noise, "remnoise": r.remnoise,
                     "rxerrors": r.rxerrors, "fixed": r.fixed}
        else:
            radio = None
        return {"radio": radio, "rates_hz": {k: round(r, 2) for k, r in sorted(self.rates.rates(now).items())}}
