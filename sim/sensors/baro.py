"""Barometer: ISA static pressure at the vehicle's altitude, plus noise, bias and drift (Pa)."""

from __future__ import annotations

from ..airframe import SensorNoise
from ..environment import isa_altitude_m, isa_pressure_pa, isa_temperature_c
from ..rng import NormalStream
from .common import Schedule, VectorNoise


class Baro:
    def __init__(self, cfg: SensorNoise, seed: int, noise: bool):
        self.noise = VectorNoise(cfg, NormalStream(seed, "baro"), noise, n=1)
        self.schedule = Schedule(cfg.rate_hz)

    def sample(self, t_us: int, alt_amsl_m: float) -> tuple[float, float, float]:
        """(abs_pressure_hpa, pressure_alt_m, temperature_c); the altitude is that of the measured pressure."""
        p = self.noise.apply1(t_us, isa_pressure_pa(alt_amsl_m))
        return p * 0.01, isa_altitude_m(p), isa_temperature_c(alt_amsl_m)
