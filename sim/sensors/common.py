"""Building blocks shared by the sensors: noise with bias and random walk, sample schedules."""

from __future__ import annotations

import math

from ..airframe import SensorNoise
from ..rng import NormalStream


class Schedule:
    """Samples due every period_us on a fixed grid starting at t0 (first sample at t0)."""

    __slots__ = ("period_us", "next_us")

    def __init__(self, rate_hz: float, t0_us: int = 0):
        self.period_us = max(1, int(round(1e6 / rate_hz)))
        self.next_us = t0_us

    def due(self, t_us: int) -> bool:
        """True (and advance) when a sample is due at t_us."""
        if t_us < self.next_us:
            return False
        self.next_us += self.period_us
        if self.next_us <= t_us:  # a long gap: resume on the grid after t_us
            self.next_us += ((t_us - self.next_us) // self.period_us + 1) * self.period_us
        return True


class VectorNoise:
    """y = truth + bias + std n per axis; bias drawn once (std bias_std), then random-walks.

    The bias is drawn first from the stream, so it depends only on the seed.
    """

    __slots__ = ("enabled", "std", "rw", "bias", "stream", "_last_us")

    def __init__(self, cfg: SensorNoise, stream: NormalStream, enabled: bool, n: int = 3):
        self.enabled = enabled and (cfg.noise_std > 0 or cfg.bias_std > 0 or cfg.random_walk > 0)
        self.std = cfg.noise_std
        self.rw = cfg.random_walk
        self.stream = stream
        self.bias = [cfg.bias_std * v for v in stream.take(n)] if self.enabled else [0.0] * n
        self._last_us = None

    def _walk(self, t_us: int) -> None:
        last, self._last_us = self._last_us, t_us
        if self.rw > 0.0 and last is not None and t_us > last:
            k = self.rw * math.sqrt((t_us - last) * 1e-6)
            for i, v in enumerate(self.stream.take(len(self.bias))):
                self.bias[i] += k * v

    def apply3(self, t_us: int, x: float, y: float, z: float) -> tuple[float, float, float]:
        if not self.enabled:
            return (x, y, z)
        self._walk(t_us)
        b = self.bias
        s = self.std
        n1, n2, n3 = self.stream.take(3)
        return (x + b[0] + s * n1, y + b[1] + s * n2, z + b[2] + s * n3)

    def apply1(self, t_us: int, x: float) -> float:
        if not self.enabled:
            return x
        self._walk(t_us)
        return x + self.bias[0] + self.std * self.stream.normal()
