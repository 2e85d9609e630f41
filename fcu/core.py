"""The firmware core: sensor samples in, actuator outputs and vehicle state out. No I/O, no clocks.

The fcu process (PIL/SITL) and the MIL runner (tools) build the same `Firmware`
and the same task table, so the bytes of control code that fly in the process
are the bytes that fly in-process. Task order per 250 Hz tick:

  sensors -> estimator -> commander (50 Hz) -> navigator (50 Hz) -> position (50 Hz)
  -> attitude -> rate -> mixer            (the process shell appends hil_out, telemetry, log)

Frames and units as everywhere: NED / FRD, SI, quaternions w-first.
"""

from __future__ import annotations

import math

from .battery import BatteryEstimator
from .commander.commander import Commander, Home
from .control.attitude import quat_to_euler
from .control.chain import ControlChain
from .control.mixer import AllocationError
from .estimator import Estimator, EstimatorConfig
from .estimator.geo import MapProjection
from .mission.store import MissionStore
from .modes.offboard import OffboardInput
from .topics import (ActuatorOutputs, AttitudeSetpoint, Estimate, ManualControl, RatesSetpoint, StatusEvent,
                     TrajectorySetpoint, MAG_BITS, BARO_BITS, NAN)

CONTROL_HZ = 250
SLOW_HZ = 50  # commander, navigator, position control
CHECKS_EVERY = 10  # of the slow ticks: pre-arm checks at 5 Hz
_IDLE = (0.0, 0.0, 0.0, 0.0)


class Firmware:
    LOG_COLUMNS = ["t_us", "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r",
                   "sp_x", "sp_y", "sp_z", "sp_vx", "sp_vy", "sp_vz", "sp_yaw",
                   "att_qw", "att_qx", "att_qy", "att_qz", "thrust", "rate_sp_p", "rate_sp_q", "rate_sp_r",
                   "torque_x", "torque_y", "torque_z", "u1", "u2", "u3", "u4", "armed", "nav_main", "nav_sub",
                   "landed"]

    def __init__(self, params, *, use_truth: bool = False):
        self.params = params
        self.use_truth = use_truth
        self.time_us = 0
        # Inputs.
        self.sensor = None
        self.gps = None
        self._gps_pending = None
        self._battery_pending = None
        self.truth = None
        self.last_mag_us = -1
        self.last_baro_us = -1
        self.manual = ManualControl(-1, 0.0, 0.0, 0.5, 0.0)
        self.offboard = OffboardInput()
        # State.
        self.estimator = Estimator(EstimatorConfig.from_params(params))
        self.estimate = Estimate(0, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.0, 0.0, (0.0, 0.0, 0.0),
                                 (0.0, 0.0, 0.0))
        self.estimator_status = None
        self.battery_est = BatteryEstimator(params)
        self.battery = self.battery_est.state
        self.home = Home()
        self.mission = MissionStore()
        self.events: list[StatusEvent] = []
        self._proj = None
        self._proj_ref = None
        self._cruise = None
        self.cruise_version = 0
        self.commander = Commander(self)
        # Control.
        self.control = ControlChain(params)
        self._params_version = params.version
        self.traj_sp = TrajectorySetpoint()
        self.att_sp = None
        self.torque = (0.0, 0.0, 0.0)
        self.thrust = 0.0
        self.flying = False  # PX4's takeoff state: False = idling on the ground
        self.outputs = ActuatorOutputs(0, _IDLE, False)
        self._slow_ticks = 0
        self._last_slow_us = None

    # -- inputs -----------------------------------------------------------------
    def on_sensor(self, s) -> None:
        self.sensor = s
        if s.fields_updated & MAG_BITS:
            self.last_mag_us = s.time_us
        if s.fields_updated & BARO_BITS:
            self.last_baro_us = s.time_us

    # GPS and battery samples belong to the sensor sample that follows them on the link:
    # they wait in a slot the next tick consumes, and a repeated sample (the sim re-offering a
    # cycle) discards them (`drop_pending`), so a re-sent cycle is never applied twice.
    def on_gps(self, g) -> None:
        self._gps_pending = g

    def on_battery(self, b) -> None:
        self._battery_pending = b

    def drop_pending(self) -> None:
        self._gps_pending = None
        self._battery_pending = None

    def on_truth(self, m) -> None:
        self.truth = m

    def set_manual(self, mc: ManualControl) -> None:
        self.manual = mc
        self.commander.manual_time_us = mc.time_us

    def event(self, severity: int, text: str) -> None:
        self.events.append(StatusEvent(self.time_us, severity, text))

    # -- geometry ---------------------------------------------------------------
    def _projection(self) -> MapProjection:
        e = self.estimate
        ref = (e.ref_lat_deg, e.ref_lon_deg)
        if self._proj_ref != ref:
            self._proj = MapProjection(*ref)
            self._proj_ref = ref
        return self._proj

    def ref_alt_amsl_m(self) -> float:
        return self.estimate.ref_alt_amsl_m

    def global_to_local(self, lat_deg: float, lon_deg: float, alt_amsl_m: float):
        n, e = self._projection().project(lat_deg, lon_deg)
        return (n, e, self.estimate.ref_alt_amsl_m - alt_amsl_m)

    def local_to_global(self, ned):
        lat, lon = self._projection().reproject(ned[0], ned[1])
        return (lat, lon, self.estimate.ref_alt_amsl_m - ned[2])

    def cruise_speed_m_s(self) -> float:
        return self._cruise if self._cruise is not None else self.params["MPC_XY_CRUISE"]

    def set_cruise_speed(self, speed_m_s: float | None) -> None:
        self._cruise = None if speed_m_s is None or speed_m_s <= 0 else min(speed_m_s, self.params["MPC_XY_VEL_MAX"])
        self.cruise_version += 1

    # -- commander hooks ----------------------------------------------------------
    def on_arm(self, t_us: int) -> None:
        self.flying = False
        self._reset_controllers()

    def on_disarm(self, t_us: int) -> None:
        self.flying = False
        self._reset_controllers()

    def on_mode_change(self, old, new, t_us: int) -> None:
        self.event(6, f"Flight mode: {new.name}")

    def fail_safe_cut(self, reason: str) -> None:
        """The sensor link is gone: motors off, disarm, say so."""
        self.commander.armed = False
        self.flying = False
        self.outputs = ActuatorOutputs(self.time_us, _IDLE, False)
        self.event(2, reason)

    # -- parameters ---------------------------------------------------------------
    def _apply_params(self) -> None:
        p = self.params
        if p.version == self._params_version:
            return
        self._params_version = p.version
        self.estimator.set_config(EstimatorConfig.from_params(p))
        try:
            self.control.refresh()
        except AllocationError as e:  # keep flying on the previous geometry, say why
            self.event(3, f"control allocation unchanged: {e}")

    def _reset_controllers(self) -> None:
        self.control.reset()

    # -- tasks ----------------------------------------------------------------------
    def add_tasks(self, sched) -> None:
        sched.add("estimator", CONTROL_HZ, 60, self.task_estimator)
        sched.add("commander", SLOW_HZ, 200, self.task_commander)
        sched.add("navigator", SLOW_HZ, 100, self.task_navigator)
        sched.add("position", SLOW_HZ, 60, self.task_position)
        sched.add("attitude", CONTROL_HZ, 40, self.task_attitude)
        sched.add("mixer", CONTROL_HZ, 30, self.task_mixer)

    def task_estimator(self, t_us: int) -> None:
        self.time_us = t_us
        self._apply_params()
        s = self.sensor
        if s is None:
            return
        if self._gps_pending is not None:
            self.gps = self._gps_pending
            self.estimator.update_gps(self._gps_pending)
            self._gps_pending = None
        if self._battery_pending is not None:
            b = self._battery_pending
            b.time_us = t_us
            self.battery = self.battery_est.update(b)
            self._battery_pending = None
        est = self.estimator.update_imu(s)
        if self.use_truth and self.truth is not None:
            est = self._truth_estimate(est)
        self.estimate = est

    def task_commander(self, t_us: int) -> None:
        self.estimator_status = self.estimator.status
        self._slow_ticks += 1
        self.commander.update(t_us, self.thrust, self._slow_ticks % CHECKS_EVERY == 1)

    def task_navigator(self, t_us: int) -> None:
        dt = 0.0 if self._last_slow_us is None else (t_us - self._last_slow_us) / 1e6
        self._last_slow_us = t_us
        c = self.commander
        if not c.armed:
            self.traj_sp = TrajectorySetpoint(t_us)
            self.att_sp = None
            return
        sp = c.mode.update(t_us, dt)
        if isinstance(sp, TrajectorySetpoint):
            self.traj_sp = sp
        else:
            self.att_sp = sp  # attitude / rates setpoint straight from the mode
            self.traj_sp = TrajectorySetpoint(t_us)

    def _wants_to_fly(self) -> bool:
        """PX4's takeoff handling: leave the ground only when the setpoint asks to climb."""
        sp = self.traj_sp
        e = self.estimate
        if not self.commander.mode.position_controlled:
            att = self.att_sp
            return att is not None and -att.thrust_body[2] > self.params["MPC_THR_HOVER"] * 0.5
        z_sp, vz_sp = sp.pos_ned_m[2], sp.vel_ned_m_s[2]
        return (z_sp == z_sp and z_sp < e.pos_ned_m[2] - 0.2) or (vz_sp == vz_sp and vz_sp < -0.3)

    def task_position(self, t_us: int) -> None:
        c = self.commander
        if not c.armed:
            self.flying = False
            return
        if not self.flying:
            if c.landed and not self._wants_to_fly():
                self.att_sp = None
                self._reset_controllers()
                return
            self.flying = True
        elif c.landed and c.mode.name in ("AUTO.LAND", "AUTO.RTL", "AUTO.MISSION") and self.commander.landed_since_us:
            # Touched down in a landing mode: idle until the auto-disarm.
            if not self._wants_to_fly():
                self.flying = False
                self.att_sp = None
                return
        if c.mode.position_controlled:
            dt = 1.0 / SLOW_HZ
            att = self.control.position(self.traj_sp, self.estimate, dt, True)
            if att is None:  # setpoint not valid for this estimate: level, descend gently
                q = _yaw_quat(self.estimate.yaw_rad)
                att = AttitudeSetpoint(t_us, q, (0.0, 0.0, -0.9 * self.params["MPC_THR_HOVER"]))
            self.att_sp = att

    def task_attitude(self, t_us: int) -> None:
        """Attitude law (ATT_CTRL_MODE) and, for the PX4 cascade, the rate PID -> normalized torque."""
        sp = self.att_sp
        if sp is None or not self.flying or not self.commander.armed:
            self.thrust = 0.0
            self.torque = (0.0, 0.0, 0.0)
            return
        dt = 1.0 / CONTROL_HZ
        landed = self.commander.landed
        if isinstance(sp, RatesSetpoint):
            self.torque = self.control.rates(sp.rates_frd_rad_s, self.estimate, dt, landed)
        else:
            self.torque = self.control.attitude(sp, self.estimate, dt, landed)
        self.thrust = -sp.thrust_body[2]

    def task_mixer(self, t_us: int) -> None:
        c = self.commander
        if not c.armed:
            self.outputs = ActuatorOutputs(t_us, _IDLE, False)
            return
        if not self.flying:
            self.outputs = ActuatorOutputs(t_us, self.control.mix((0.0, 0.0, 0.0), 0.0, True), True)
            return
        self.outputs = ActuatorOutputs(t_us, self.control.mix(self.torque, self.thrust, True), True)

    @property
    def rates_sp(self):
        return self.control.rates_sp

    # -- debug: ground truth as the estimate (--truth) ------------------------------
    def _truth_estimate(self, est: Estimate) -> Estimate:
        m = self.truth
        q = tuple(m.attitude_quaternion)
        roll, pitch, yaw = quat_to_euler(q)
        n, e, d = self.global_to_local(m.lat * 1e-7, m.lon * 1e-7, m.alt * 1e-3) if est.global_valid else est.pos_ned_m
        return Estimate(est.time_us, q, (m.rollspeed, m.pitchspeed, m.yawspeed), roll, pitch, yaw, (n, e, d),
                        (m.vx * 0.01, m.vy * 0.01, m.vz * 0.01), est.accel_ned_m_s2, est.ref_lat_deg,
                        est.ref_lon_deg, est.ref_alt_amsl_m, True, est.local_valid, est.global_valid,
                        est.dist_bottom_m, est.eph_m, est.epv_m)

    # -- log row -------------------------------------------------------------------
    def log_row(self):
        e = self.estimate
        sp = self.traj_sp
        att = self.att_sp if isinstance(self.att_sp, AttitudeSetpoint) else None
        q = att.q_d_wxyz if att is not None else (NAN, NAN, NAN, NAN)
        c = self.commander
        return (self.time_us, *e.pos_ned_m, *e.vel_ned_m_s, *e.q_wxyz, *e.rates_frd_rad_s,
                *sp.pos_ned_m, *sp.vel_ned_m_s, sp.yaw_rad, *q, self.thrust, *self.rates_sp, *self.torque,
                *self.outputs.controls, float(c.armed), float(c.mode.main), float(c.mode.sub), float(c.landed))


def _yaw_quat(yaw: float):
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
