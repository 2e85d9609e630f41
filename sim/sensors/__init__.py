"""Sensor models: IMU (accel + gyro), magnetometer, barometer, GPS. Noise + bias, seeded RNG.

Each sensor has a rate, white noise (std per sample), a constant bias drawn once per run from
its own seeded stream, an optional bias random walk, and obeys the plant's global noise switch
(noise off: readings are the exact truth). Readings are NamedTuples (readings.py).
"""

from .readings import (ACCEL_BITS, BARO_BITS, GYRO_BITS, MAG_BITS, GpsReading,  # noqa: F401
                       SensorReading)
