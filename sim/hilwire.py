"""Plant readings -> HIL MAVLink field values: the one place the wire's units are chosen.

The plant speaks NED/FRD floats in SI units; the wire speaks HIL_SENSOR / HIL_GPS /
HIL_STATE_QUATERNION / BATTERY_STATUS in MAVLink's (degE7, mm, cm, cm/s, cdeg, mV, cA ...).
The sim's link (link.py) packs these field values, and the MIL runner (tools/mil.py) hands
the very same values to the firmware in-process, so both see identical inputs.

`STATE_LOG_COLUMNS` is the layout of the per-cycle state rows both of them record (the sim's
state log, a MIL run's sim states): vehicle time, the plant state `x`, on-ground, the four
controls and armed, then the world's collision flag and clearance (sim/world.py).
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

G0 = 9.80665  # HIL_STATE_QUATERNION carries accelerations in mG

STATE_LOG_COLUMNS = (["t_us", "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r",
                      "w1", "w2", "w3", "w4", "on_ground", "u1", "u2", "u3", "u4", "armed",
                      "collision", "clearance_m"])
# collision: 1 while the vehicle touches an obstacle; clearance_m: to the nearest one (inf: none).


def hil_sensor_fields(s) -> tuple:
    """HIL_SENSOR arguments, in pymavlink's order, from a SensorReading."""
    ax, ay, az = s.accel_frd_m_s2
    gx, gy, gz = s.gyro_frd_rad_s
    mx, my, mz = s.mag_frd_gauss
    return (s.time_us, ax, ay, az, gx, gy, gz, mx, my, mz, s.abs_pressure_hpa, 0.0, s.pressure_alt_m,
            s.temperature_c, s.fields_updated, 0)


def hil_gps_fields(g) -> tuple:
    """HIL_GPS arguments from a GpsReading: degE7, mm, cm, cm/s, cdeg."""
    vn, ve, vd = g.vel_ned_m_s
    vel = math.sqrt(vn * vn + ve * ve)
    cog = (math.degrees(math.atan2(ve, vn)) % 360.0) if vel > 0.05 else 0.0
    return (g.time_us, g.fix_type, int(round(g.lat_deg * 1e7)), int(round(g.lon_deg * 1e7)),
            int(round(g.alt_amsl_m * 1000.0)), _u16(g.eph_m * 100.0), _u16(g.epv_m * 100.0),
            _u16(vel * 100.0), _i16(vn * 100.0), _i16(ve * 100.0), _i16(vd * 100.0),
            _u16(cog * 100.0), g.satellites, 0, 0)


def hil_state_quaternion_fields(tr, time_us: int) -> tuple:
    """HIL_STATE_QUATERNION arguments from the plant's Truth at `time_us`: rad, rad/s, degE7, mm, cm/s, mG."""
    qw, qx, qy, qz = tr.q_wxyz
    p, q, r = tr.rates_frd_rad_s
    vn, ve, vd = tr.vel_ned_m_s
    ax, ay, az = tr.accel_frd_m_s2
    return (time_us, [qw, qx, qy, qz], p, q, r,
            int(round(tr.lat_deg * 1e7)), int(round(tr.lon_deg * 1e7)), int(round(tr.alt_amsl_m * 1000.0)),
            _i16(vn * 100.0), _i16(ve * 100.0), _i16(vd * 100.0), 0, 0,
            _i16(ax / G0 * 1000.0), _i16(ay / G0 * 1000.0), _i16(az / G0 * 1000.0))


def battery_fields(b) -> tuple:
    """BATTERY_STATUS arguments from a BatteryReading (the sim's power module): mV, cA, mAh, %."""
    cells = [65535] * 10
    cells[0] = min(65534, int(round(b.voltage_v * 1000.0)))
    return (0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, 2500, cells,
            int(round(b.current_a * 100.0)), int(round(b.consumed_mah)), -1, int(round(b.remaining * 100.0)))


def _u16(v: float) -> int:
    return 0 if v < 0 else (65534 if v > 65534 else int(round(v)))


def _i16(v: float) -> int:
    return -32767 if v < -32767 else (32767 if v > 32767 else int(round(v)))


UNKNOWN_CM = 65535  # OBSTACLE_DISTANCE: a sector with no sensor


def obstacle_distance_fields(r, sensor) -> tuple:
    """OBSTACLE_DISTANCE arguments from a RangeReading of a sim.world.RangeSensor, as PX4 reads them:
    72 distances in cm (max_distance + 1: nothing in range; UINT16_MAX: no sector there), the
    increment and the first sector's angle in degrees from the nose, body FRD frame, laser."""
    min_cm = int(round(sensor.min_range_m * 100.0))
    max_cm = min(int(round(sensor.max_range_m * 100.0)), 65533)
    d = [UNKNOWN_CM] * 72
    for i, v in enumerate(r.distances_m):
        d[i] = max_cm + 1 if v == math.inf else min(max(int(round(v * 100.0)), min_cm), max_cm)
    inc = sensor.increment_deg
    return (r.time_us, mavlink.MAV_DISTANCE_SENSOR_LASER, d, min(255, int(round(inc))), min_cm, max_cm,
            inc, sensor.angle_offset_deg, mavlink.MAV_FRAME_BODY_FRD)
