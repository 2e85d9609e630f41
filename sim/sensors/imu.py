"""IMU: accelerometer (specific force, m/s^2) and gyroscope (rad/s), body FRD, every sample."""

from __future__ import annotations

from ..airframe import SensorNoise
from ..rng import NormalStream
from .common import VectorNoise


class Imu:
    def __init__(self, accel: SensorNoise, gyro: SensorNoise, seed: int, noise: bool):
        self.accel = VectorNoise(accel, NormalStream(seed, "accel"), noise)
        self.gyro = VectorNoise(gyro, NormalStream(seed, "gyro"), noise)

    def sample(self, t_us: int, specific_force_frd, rates_frd):
        """(accel, gyro) readings for the true specific force and body rates."""
        return self.accel.apply3(t_us, *specific_force_frd), self.gyro.apply3(t_us, *rates_frd)
