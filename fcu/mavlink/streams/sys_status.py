"""SYS_STATUS: sensors present / enabled / healthy (MAVSDK's health), PREARM_CHECK, battery, load."""

from ..dialect import mavlink as m

MSG = "SYS_STATUS"

GYRO, ACCEL, MAG, BARO = (m.MAV_SYS_STATUS_SENSOR_3D_GYRO, m.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
                          m.MAV_SYS_STATUS_SENSOR_3D_MAG, m.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE)
GPS = m.MAV_SYS_STATUS_SENSOR_GPS
CONTROL = (m.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | m.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
           | m.MAV_SYS_STATUS_SENSOR_YAW_POSITION | m.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
           | m.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | m.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS)
AHRS, BATTERY, PREARM = m.MAV_SYS_STATUS_AHRS, m.MAV_SYS_STATUS_SENSOR_BATTERY, m.MAV_SYS_STATUS_PREARM_CHECK
PRESENT = GYRO | ACCEL | MAG | BARO | GPS | CONTROL | AHRS | BATTERY | PREARM


def health(fw, t_us: int) -> int:
    from ...commander.checks import baro, imu, mag, sim_link

    h = CONTROL
    # The IMU plausibility check assumes the vehicle at rest: it is a pre-arm check, not a
    # health one, so in flight a fresh sample is all "healthy" asks.
    if sim_link.check(fw, t_us) is None and (fw.commander.armed or imu.check(fw, t_us) is None):
        h |= GYRO | ACCEL
    if mag.check(fw, t_us) is None:
        h |= MAG
    if baro.check(fw, t_us) is None:
        h |= BARO
    st = fw.estimator_status
    if st is not None and st.attitude_ok:
        h |= AHRS
    g = fw.gps
    if (g is not None and g.fix_type >= 3 and st is not None and st.global_position_ok):
        h |= GPS
    b = fw.battery
    if b.valid and b.remaining >= fw.params["BAT_LOW_THR"]:
        h |= BATTERY
    if fw.commander.prearm_ok:
        h |= PREARM
    return h


def build(v):
    fw = v.fw
    b = fw.battery
    volt = int(b.voltage_v * 1000) if b.valid else 65535
    return m.MAVLink_sys_status_message(
        PRESENT, PRESENT, health(fw, fw.time_us), min(1000, int(10 * v.load_pct())), min(volt, 65535),
        int(b.current_a * 100) if b.valid else -1, int(round(b.remaining * 100)) if b.valid else -1,
        0, 0, 0, 0, 0, 0)
