"""The health report (PX4's health_and_arming_checks, the part SYS_STATUS shows): one bit per subsystem.

The bits are the firmware's own; the MAVLink layer maps them onto MAV_SYS_STATUS_SENSOR
(fcu/mavlink/streams/sys_status.py). Computed by the commander at every tick.
"""

from __future__ import annotations

from .checks import baro, imu, mag, sim_link

GYRO, ACCEL, MAG, BARO, GPS, AHRS, BATTERY = (1 << i for i in range(7))


def flags(c, t_us: int) -> int:
    """What is healthy now, for commander `c`."""
    bus = c.bus
    h = 0
    # The IMU plausibility check assumes the vehicle at rest: it is a pre-arm check, not a
    # health one, so in flight a fresh sample is all "healthy" asks.
    st = bus.estimator_status
    if sim_link.check(c, t_us) is None and (c.armed or imu.check(c, t_us) is None):
        if st is None or st.gyro_ok:
            h |= GYRO
        if st is None or st.accel_ok:
            h |= ACCEL
    # present and updating, and not judged stuck or garbage by the estimator
    if mag.check(c, t_us) is None and (st is None or st.mag_ok):
        h |= MAG
    if baro.check(c, t_us) is None and (st is None or st.baro_ok):
        h |= BARO
    if st is not None and st.attitude_ok:
        h |= AHRS
    g = bus.gps
    if g is not None and g.fix_type >= 3 and st is not None and st.global_position_ok:
        h |= GPS
    b = bus.battery
    if b.valid and b.remaining >= c.params["BAT_LOW_THR"] and not c.sensor_faults.battery_lost:
        h |= BATTERY
    return h
