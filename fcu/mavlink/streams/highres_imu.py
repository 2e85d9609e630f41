"""HIGHRES_IMU: the latest sensor sample with the calibration applied (PX4: sensor_combined), as the estimator uses it."""

from ..dialect import mavlink as m
from . import builder

MSG = "HIGHRES_IMU"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    s = v.bus.sensor_combined
    if s is None:
        return None
    ax, ay, az = s.accel_frd_m_s2
    gx, gy, gz = s.gyro_frd_rad_s
    mx, my, mz = s.mag_frd_gauss
    return (s.time_us, ax, ay, az, gx, gy, gz, mx, my, mz, s.baro_pressure_hpa, 0.0,
            s.baro_alt_m, s.temperature_c, s.fields_updated & 0xFFFF, 0)


CLASS = m.MAVLink_highres_imu_message
build = builder(fields, CLASS)
