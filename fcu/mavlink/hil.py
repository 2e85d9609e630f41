"""The fcu's end of PX4's simulator interface: HIL messages -> topics (the wire's units undone here).

These functions read attributes only, so the MIL runner (tools/mil.py) can hand them
the same field values the wire would carry, quantized the same way, and the
firmware sees bit-identical inputs in-process and over MAVLink.
"""

from __future__ import annotations

import math

from ..topics import BatterySample, GpsSample, ObstacleDistance, SensorSample


def sensor_from_hil(m) -> SensorSample:
    return SensorSample(m.time_usec, (m.xacc, m.yacc, m.zacc), (m.xgyro, m.ygyro, m.zgyro), (m.xmag, m.ymag, m.zmag),
                        m.abs_pressure, m.pressure_alt, m.temperature, m.fields_updated)


def sensor_from_fields(f) -> SensorSample:
    """The same from HIL_SENSOR's fields in pymavlink's constructor order (the iolib.fast path):
    time_usec, xacc..zacc, xgyro..zgyro, xmag..zmag, abs_pressure, diff_pressure, pressure_alt,
    temperature, fields_updated, id."""
    return SensorSample(f[0], (f[1], f[2], f[3]), (f[4], f[5], f[6]), (f[7], f[8], f[9]), f[10], f[12], f[13], f[14])


def gps_from_hil(m) -> GpsSample:
    return GpsSample(m.time_usec, m.fix_type, m.lat * 1e-7, m.lon * 1e-7, m.alt * 1e-3, m.eph * 0.01, m.epv * 0.01,
                     (m.vn * 0.01, m.ve * 0.01, m.vd * 0.01), m.satellites_visible)


def battery_from_hil(m) -> BatterySample:
    """BATTERY_STATUS carries no time: the firmware stamps it with the sensor sample it precedes."""
    v = m.voltages[0] * 1e-3 if m.voltages[0] != 65535 else math.nan
    return BatterySample(0, v, m.current_battery * 0.01)


def obstacle_from_hil(m) -> ObstacleDistance:
    """OBSTACLE_DISTANCE as PX4 reads it: increment_f wins over the integer increment when set."""
    inc = m.increment_f if m.increment_f > 0 else float(m.increment)
    return ObstacleDistance(m.time_usec, m.sensor_type, tuple(m.distances), inc, m.min_distance, m.max_distance,
                            m.angle_offset, m.frame)
