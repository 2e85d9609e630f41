"""SYS_STATUS: sensors present / enabled / healthy (MAVSDK's health), PREARM_CHECK, battery, load."""

from ...commander import health
from ..dialect import mavlink as m
from . import builder

MSG = "SYS_STATUS"

GYRO, ACCEL, MAG, BARO = (m.MAV_SYS_STATUS_SENSOR_3D_GYRO, m.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
                          m.MAV_SYS_STATUS_SENSOR_3D_MAG, m.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE)
GPS = m.MAV_SYS_STATUS_SENSOR_GPS
CONTROL = (m.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | m.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
           | m.MAV_SYS_STATUS_SENSOR_YAW_POSITION | m.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
           | m.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | m.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS)
AHRS, BATTERY, PREARM = m.MAV_SYS_STATUS_AHRS, m.MAV_SYS_STATUS_SENSOR_BATTERY, m.MAV_SYS_STATUS_PREARM_CHECK
PRESENT = GYRO | ACCEL | MAG | BARO | GPS | CONTROL | AHRS | BATTERY | PREARM
GEOFENCE = m.MAV_SYS_STATUS_GEOFENCE
# The commander's health bits (fcu/commander/health.py) -> MAV_SYS_STATUS_SENSOR.
_BITS = ((health.GYRO, GYRO), (health.ACCEL, ACCEL), (health.MAG, MAG), (health.BARO, BARO), (health.GPS, GPS),
         (health.AHRS, AHRS), (health.BATTERY, BATTERY))


def sensors_health(vs) -> int:
    h = CONTROL
    for ours, theirs in _BITS:
        if vs.health & ours:
            h |= theirs
    if vs.prearm_ok:
        h |= PREARM
    return h


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    b = v.bus.battery
    volt = int(b.voltage_v * 1000) if b.valid else 65535
    present = enabled = PRESENT
    healthy = sensors_health(v.bus.vehicle_status)
    gf = v.bus.geofence_status
    if gf.configured:  # MAV_SYS_STATUS_GEOFENCE: set up; enforced while GF_ACTION is set; healthy unless breached
        present |= GEOFENCE
        enabled |= GEOFENCE if gf.action != 0 else 0
        healthy |= GEOFENCE if not gf.breached else 0
    return (
        present, enabled, healthy, min(1000, int(10 * v.load_pct())), min(volt, 65535),
        int(b.current_a * 100) if b.valid else -1, int(round(b.remaining * 100)) if b.valid else -1,
        0, 0, 0, 0, 0, 0)


CLASS = m.MAVLink_sys_status_message
build = builder(fields, CLASS)
