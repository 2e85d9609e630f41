"""Sensor data validation (PX4's DataValidator, the part one sensor needs): no data, stuck, garbage.

A sensor is judged from its samples alone, as firmware must:
- no data: no new sample (HIL_SENSOR's fields_updated) for `timeout_s`;
- stuck: every axis bit-identical for `stuck_samples` samples in a row while the vehicle flies (real
  sensor noise never repeats a float exactly; at rest, a noise-free simulation may, so the count
  runs only in the air, as PX4's equal-value check would misfire on a noise-free bench, and skips a
  sample that is exactly zero on every axis: a noise-free gyro in a straight climb reads 0.0, a
  frozen real one never does);
- garbage: samples that jump further than the vehicle can move in one sample period (`max_jump`
  on any axis), or that are not finite or outside `norm_range`: a leaky count of such samples
  (+1 each, -0.2 per plausible one) reaching GARBAGE_COUNT flags the sensor until it drains to 0.
`fault` is "" while the sensor is healthy, else what is wrong ("stuck", "garbage"); staleness is
asked with `stale(t_us)`. Plain attributes (picklable); no clock, no I/O.
"""

from __future__ import annotations

from math import isfinite, sqrt

GARBAGE_COUNT = 5.0
GOOD_DRAIN = 0.2


class Validator:
    __slots__ = ("name", "timeout_us", "stuck_samples", "max_jump", "norm_lo", "norm_hi", "t_last_us", "last",
                 "equal", "bad", "fault")

    def __init__(self, name: str, timeout_s: float, stuck_samples: int, max_jump: float,
                 norm_range: tuple[float, float] | None = None):
        self.name = name
        self.timeout_us = int(timeout_s * 1e6)
        self.stuck_samples = stuck_samples
        self.max_jump = max_jump
        self.norm_lo, self.norm_hi = norm_range if norm_range is not None else (-1.0, float("inf"))
        self.reset()

    def reset(self) -> None:
        self.t_last_us = None
        self.last = None
        self.equal = 0
        self.bad = 0.0
        self.fault = ""

    def put(self, t_us: int, v: tuple, in_air: bool) -> bool:
        """A new sample; True while it may be used (the sensor is not judged stuck or garbage)."""
        self.t_last_us = t_us
        last, self.last = self.last, v
        implausible = False
        if last is not None:
            if v == last:
                if in_air and any(v):  # (else the count waits: a noise-free bench repeats itself)
                    self.equal += 1
            else:
                self.equal = 0
                j = self.max_jump
                for a, b in zip(v, last):
                    d = a - b
                    if not -j <= d <= j:  # (also NaN)
                        implausible = True
                        break
        if not implausible:
            s = 0.0
            for a in v:
                s += a * a
            implausible = not (isfinite(s) and self.norm_lo <= sqrt(s) <= self.norm_hi)
        if implausible:
            self.bad = min(2 * GARBAGE_COUNT, self.bad + 1.0)
        elif self.bad > 0.0:
            self.bad = max(0.0, self.bad - GOOD_DRAIN)
        if self.bad >= GARBAGE_COUNT or (self.fault == "garbage" and self.bad > 0.0):
            self.fault = "garbage"
        elif self.equal >= self.stuck_samples:
            self.fault = "stuck"
        else:
            self.fault = ""
        return not self.fault

    def stale(self, t_us: int) -> bool:
        return self.t_last_us is None or t_us - self.t_last_us > self.timeout_us

    def state(self, t_us: int) -> str:
        """"" when healthy, else "no data", "stuck" or "garbage"."""
        if self.stale(t_us):
            return "no data"
        return self.fault
