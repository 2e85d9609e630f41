"""What the sensors report. Units in the names; body axes FRD, world NED."""

from __future__ import annotations

from typing import NamedTuple

# MAVLink HIL_SENSOR fields_updated bits.
ACCEL_BITS = 0x7       # xacc, yacc, zacc
GYRO_BITS = 0x38       # xgyro, ygyro, zgyro
MAG_BITS = 0x1C0       # xmag, ymag, zmag
BARO_BITS = 0x1A00     # abs_pressure (0x200), pressure_alt (0x800), temperature (0x1000)


class SensorReading(NamedTuple):
    time_us: int
    accel_frd_m_s2: tuple[float, float, float]   # specific force
    gyro_frd_rad_s: tuple[float, float, float]
    mag_frd_gauss: tuple[float, float, float]     # held between magnetometer samples
    abs_pressure_hpa: float                       # held between barometer samples
    pressure_alt_m: float                         # ISA pressure altitude of abs_pressure
    temperature_c: float
    fields_updated: int                           # which of the above are new this sample


class GpsReading(NamedTuple):
    time_us: int
    fix_type: int          # MAVLink GPS_FIX_TYPE: 1 no fix, 3 3D fix
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    eph_m: float
    epv_m: float
    vel_ned_m_s: tuple[float, float, float]
    cog_deg: float         # course over ground of vel_ned, [0, 360)
    satellites: int


class RangeReading(NamedTuple):
    """The range sensor's sectors (sim.world.RangeSensor): metres along each sector's ray, inf where
    nothing is within max_range_m."""
    time_us: int
    distances_m: tuple
