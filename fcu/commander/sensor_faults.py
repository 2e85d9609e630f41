"""Sensor failures as the commander meets them, and PX4's reactions.

The estimator judges every sensor from its data (fcu/estimator/validator.py: no data, stuck, garbage)
and lists what it found in `estimator_status.sensor_faults`; the battery's telemetry is judged here by
its age. Each new fault is announced once, in PX4's sensor voter's words ("Gyro #0 fail: STALE!"),
with what it costs, and a recovery too. Reactions, as PX4 has them:
- gyro or accelerometer (one IMU: no attitude estimate left): in the air, flight termination, PX4's
  fallback when not even the attitude is known (no mode can fly without it); on the ground, no arming;
- magnetometer: a warning; the heading goes on from the gyro (EKF2 keeps its yaw, no failsafe);
- barometer: a warning; height from GPS (EKF2's fallback height source), no failsafe;
- battery telemetry: a warning and the battery health bit (PX4's battery_unhealthy: warning only);
- GPS: the estimator's position loss, handled by failsafe.py (COM_POS_FS_DELAY, COM_POSCTL_NAVL).
"""

from __future__ import annotations

from .failsafe import TERMINATE

BATTERY_TIMEOUT_US = 5_000_000  # PX4's battery status time-out
LABELS = {"gyro": "Gyro", "accel": "Accel", "magnetometer": "Mag", "barometer": "Baro"}
FLAGS = {"no data": "TIMEOUT", "stuck": "STALE", "garbage": "ERR DNST"}
CONSEQUENCE = {"gyro": "no attitude estimate", "accel": "no attitude estimate",
               "magnetometer": "heading from the gyro alone", "barometer": "height from GPS"}


class SensorFaults:
    def __init__(self, commander):
        self.c = commander
        self.known: tuple = ()
        self.battery_lost = False

    def imu_failed(self) -> str:
        """The first gyro / accelerometer fault in force ("" if none)."""
        return next((f for f in self.known if f.startswith(("gyro", "accel"))), "")

    def update(self, t_us: int) -> None:
        c = self.c
        st = c.bus.estimator_status
        faults = st.sensor_faults if st is not None else ()
        if faults != self.known:
            for f in faults:
                if f not in self.known:
                    sensor, _, state = f.partition(" ")
                    imu = sensor in ("gyro", "accel")
                    c.event(2 if imu else 4, f"{LABELS[sensor]} #0 fail: {FLAGS[state]}! ({CONSEQUENCE[sensor]})")
            for f in self.known:
                if f.partition(" ")[0] not in {g.partition(" ")[0] for g in faults}:
                    c.event(6, f"{LABELS[f.partition(' ')[0]]} #0 recovered")
            self.known = faults
        b = c.bus.battery
        lost = b.valid and t_us - b.time_us > BATTERY_TIMEOUT_US
        if lost != self.battery_lost:
            self.battery_lost = lost
            c.event(4 if lost else 6, "Battery #1 fail: TIMEOUT! (no battery data)" if lost else "Battery #1 recovered")
        imu = self.imu_failed()
        if imu and c.armed and not c.landed:
            c.trigger_failsafe(f"attitude estimate lost ({imu})", TERMINATE, t_us)
