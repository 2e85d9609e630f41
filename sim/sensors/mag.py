"""Magnetometer: the earth's field (a fixed NED vector, gauss) rotated into body FRD."""

from __future__ import annotations

from ..airframe import SensorNoise
from ..dynamics import world_to_body
from ..rng import NormalStream
from .common import Schedule, VectorNoise


class Mag:
    def __init__(self, cfg: SensorNoise, field_ned_gauss, seed: int, noise: bool):
        self.field = tuple(float(v) for v in field_ned_gauss)
        self.noise = VectorNoise(cfg, NormalStream(seed, "mag"), noise)
        self.schedule = Schedule(cfg.rate_hz)

    def sample(self, t_us: int, qw: float, qx: float, qy: float, qz: float) -> tuple[float, float, float]:
        return self.noise.apply3(t_us, *world_to_body(qw, qx, qy, qz, *self.field))
