"""The firmware core: sensor samples in, actuator outputs and vehicle state out. No I/O, no clocks.

The fcu process (PIL/SITL) and the MIL runner (tools) build the same `Firmware` and run
its tasks from the same table (fcu/tasks.py), so the bytes of control code that fly in
the process are the bytes that fly in-process. The tasks talk through the bus
(fcu/topics.py); the outside world reaches the core through:

- `bus`: the latest topics, read-only from outside (telemetry, logs, tests);
- the input methods (`on_sensor`, `on_gps`, `on_battery`, `on_truth`, `set_manual`,
  `put_offboard`, `put_follow_target`), which the links call between ticks;
- `commander`: every request (arm, modes, takeoff, land, home, failsafes) with its result;
- `params`, `mission`, `fence`, `rally` (the stored lists), `frame` (lat/lon <-> the estimate's NED),
  `cruise` (DO_CHANGE_SPEED), and `take_events()` (what to tell the ground).

Frames and units as everywhere: NED / FRD, SI, quaternions w-first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from .battery import BatteryEstimator
from .commander.commander import Commander
from .control import takeoff
from .control.attitude import quat_to_euler
from .control.chain import ControlChain
from .control.mixer import AllocationError
from .estimator import Estimator, EstimatorConfig
from .estimator.geo import LocalFrame
from .mission import feasibility
from .mission.fence import FenceStore
from .mission.rally import RallyStore
from .mission.store import MissionStore
from .modes.context import CruiseSpeed, ModeContext
from .sensors.correction import SensorCorrection
from .tasks import CONTROL_HZ, SLOW_HZ
from .topics import (BARO_BITS, IDLE_OUTPUTS, MAG_BITS, NAN, ActuatorOutputs, AttitudeSetpoint, Bus, ControlMode,
                     FollowTargetSample, OffboardSetpoint, RatesSetpoint, SensorTimes, StatusEvent, TakeoffStatus,
                     TorqueThrustSetpoint, TrajectorySetpoint)

CHECKS_EVERY = 10  # of the slow ticks: pre-arm checks at 5 Hz
_ZERO3 = (0.0, 0.0, 0.0)
_NO_TORQUE = TorqueThrustSetpoint()


@dataclass
class LinkFailures:
    """Failures injected into the firmware's own inputs (fcu/mavlink/failure.py); plain attributes."""

    rc_signal_lost: bool = False      # the RC receiver hears nothing: MANUAL_CONTROL is ignored
    mavlink_lost: set = field(default_factory=set)  # ground links (0-based) that carry no signal


class Firmware:
    LOG_COLUMNS = ["t_us", "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r",
                   "sp_x", "sp_y", "sp_z", "sp_vx", "sp_vy", "sp_vz", "sp_yaw",
                   "att_qw", "att_qx", "att_qy", "att_qz", "thrust", "rate_sp_p", "rate_sp_q", "rate_sp_r",
                   "torque_x", "torque_y", "torque_z", "u1", "u2", "u3", "u4", "armed", "nav_main", "nav_sub",
                   "landed"]

    def __init__(self, params, *, use_truth: bool = False, bus: Bus | None = None):
        self.params = params
        self.use_truth = use_truth
        self.time_us = 0
        self.bus = bus if bus is not None else Bus()
        self.events: list[StatusEvent] = []
        self.link_failures = LinkFailures()
        self._gps_pending = None
        self._battery_pending = None
        self.estimator = Estimator(EstimatorConfig.from_params(params))
        self.battery_est = BatteryEstimator(params)
        self.mission = MissionStore(check=self._mission_check)
        self.fence = FenceStore()
        self.rally = RallyStore()
        self.frame = LocalFrame()
        self.cruise = CruiseSpeed(params)
        self.commander = Commander(ModeContext(self.bus, params, self.mission, self.frame, self.cruise, self.event,
                                               self.fence, self.rally))
        self.control = ControlChain(params)
        self.correction = SensorCorrection(params)
        self._params_version = params.version
        self._slow_ticks = 0
        self._last_slow_us = None

    def _mission_check(self, items) -> None:
        """A mission's feasibility against the current home (fcu/mission/feasibility.py)."""
        home = self.bus.home
        feasibility.check(items, home.alt_amsl_m if home.valid else None)

    def tasks(self) -> dict:
        """The core's task functions by their name in the task table (fcu/tasks.py)."""
        return {"estimator": self.task_estimator, "estimator_status": self.task_estimator_status,
                "commander": self.task_commander, "navigator": self.task_navigator, "position": self.task_position,
                "attitude": self.task_attitude, "mixer": self.task_mixer}

    # -- inputs (between ticks) ----------------------------------------------------------
    def on_sensor(self, s) -> None:
        bus = self.bus
        bus.sensor = s
        fu = s.fields_updated
        if fu & (MAG_BITS | BARO_BITS):
            times = bus.sensor_times
            bus.sensor_times = SensorTimes(s.time_us if fu & MAG_BITS else times.mag_us,
                                           s.time_us if fu & BARO_BITS else times.baro_us)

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
        self.bus.truth = m

    def on_obstacle_distance(self, od) -> None:
        """The range sensor's sectors (topics.ObstacleDistance), stamped by the simulator."""
        self.bus.obstacle_distance = od

    def set_manual(self, mc) -> None:
        if self.link_failures.rc_signal_lost:  # (failure rc_signal off) the receiver hears nothing
            return
        self.bus.manual_control = mc

    def put_offboard(self, setpoint) -> None:
        """An external setpoint (TrajectorySetpoint, AttitudeSetpoint or RatesSetpoint), now."""
        self.bus.offboard_setpoint = OffboardSetpoint(self.time_us, self.bus.offboard_setpoint.count + 1, setpoint)

    def put_follow_target(self, lat_deg: float, lon_deg: float, alt_amsl_m: float, vel_ned_m_s) -> None:
        """A FOLLOW_TARGET report of the target's position (NED velocity, NaN where unknown), now."""
        self.bus.follow_target = FollowTargetSample(self.time_us, self.bus.follow_target.count + 1, lat_deg, lon_deg,
                                                    alt_amsl_m, tuple(vel_ned_m_s))

    def event(self, severity: int, text: str) -> None:
        self.events.append(StatusEvent(self.time_us, severity, text))

    def take_events(self) -> list[StatusEvent]:
        """The events since the last call, oldest first."""
        ev, self.events = self.events, []
        return ev

    def fail_safe_cut(self, reason: str) -> None:
        """The sensor link is gone: motors off, disarm, say so."""
        self.commander.cut_motors(self.time_us, reason)
        self.bus.actuator_outputs = ActuatorOutputs(self.time_us, IDLE_OUTPUTS.controls, False)

    # -- parameters ---------------------------------------------------------------
    def _apply_params(self) -> None:
        p = self.params
        if p.version == self._params_version:
            return
        self._params_version = p.version
        self.estimator.set_config(EstimatorConfig.from_params(p))
        self.correction = SensorCorrection(p)
        try:
            self.control.refresh()
        except AllocationError as e:  # keep flying on the previous geometry, say why
            self.event(3, f"control allocation unchanged: {e}")

    # -- tasks ----------------------------------------------------------------------
    def task_estimator(self, t_us: int) -> None:
        self.time_us = t_us
        self._apply_params()
        bus = self.bus
        s = bus.sensor
        if s is None:
            return
        g = self._gps_pending
        if g is not None:
            bus.gps = g
            self.estimator.update_gps(g)
            self._gps_pending = None
        b = self._battery_pending
        if b is not None:
            bus.battery = self.battery_est.update(replace(b, time_us=t_us))
            self._battery_pending = None
        vs = bus.vehicle_status
        self.estimator.in_air = vs.armed and not vs.landed
        s = bus.sensor_combined = self.correction.apply(s)
        est = self.estimator.update_imu(s)
        if self.use_truth and bus.truth is not None:
            est = self._truth_estimate(est)
        bus.estimate = est

    def task_estimator_status(self, t_us: int) -> None:
        self.bus.estimator_status = self.estimator.status

    def task_commander(self, t_us: int) -> None:
        self._slow_ticks += 1
        self.commander.update(t_us, self._slow_ticks % CHECKS_EVERY == 1)

    def task_navigator(self, t_us: int) -> None:
        dt = 0.0 if self._last_slow_us is None else (t_us - self._last_slow_us) / 1e6
        self._last_slow_us = t_us
        bus = self.bus
        c = self.commander
        if not bus.vehicle_status.armed:
            bus.trajectory_setpoint = TrajectorySetpoint(t_us)
            bus.attitude_setpoint = None
            return
        mode = c.mode
        sp = mode.update(t_us, dt)
        position = isinstance(sp, TrajectorySetpoint)
        if position:
            bus.trajectory_setpoint = sp
        else:
            bus.attitude_setpoint = sp  # attitude / rates setpoint straight from the mode
            bus.trajectory_setpoint = TrajectorySetpoint(t_us)
        bus.control_mode = ControlMode(t_us, mode.position_controlled)
        if mode.completed:
            c.mode_completed(t_us)

    def task_position(self, t_us: int) -> None:
        bus = self.bus
        vs = bus.vehicle_status
        ts = bus.takeoff_status
        position_enabled = bus.control_mode.position_enabled
        if vs.armed:
            sp = bus.trajectory_setpoint
            att = bus.attitude_setpoint
            wants = takeoff.wants_to_fly(position_enabled, sp.pos_ned_m[2], sp.vel_ned_m_s[2],
                                         bus.estimate.pos_ned_m[2], -att.thrust_body[2] if att is not None else None,
                                         self.params["MPC_THR_HOVER"])
        else:
            wants = False
        mode = self.commander.mode
        state, armed_since, reset = takeoff.step(
            ts.state, ts.armed_since_us, armed=vs.armed, now_armed_since_us=vs.armed_since_us, landed=vs.landed,
            touched_down=vs.landed and mode.idles_on_touchdown and bool(vs.landed_since_us), wants=wants)
        if state != ts.state or armed_since != ts.armed_since_us:
            bus.takeoff_status = TakeoffStatus(t_us, state, armed_since)
        if reset:
            self.control.reset()
        if state != takeoff.FLIGHT:
            if state == takeoff.GROUND:
                bus.attitude_setpoint = None
            return
        if position_enabled:
            e = bus.estimate
            att = self.control.position(bus.trajectory_setpoint, e, 1.0 / SLOW_HZ, True)
            if att is None:  # setpoint not valid for this estimate: level, descend gently
                q = _yaw_quat(e.yaw_rad)
                att = AttitudeSetpoint(t_us, q, (0.0, 0.0, -0.9 * self.params["MPC_THR_HOVER"]))
            bus.attitude_setpoint = att

    def _flying(self) -> bool:
        """In flight on the current arming (a disarm and re-arm between two position ticks is not)."""
        ts = self.bus.takeoff_status
        vs = self.bus.vehicle_status
        return vs.armed and ts.state == takeoff.FLIGHT and ts.armed_since_us == vs.armed_since_us

    def task_attitude(self, t_us: int) -> None:
        """Attitude law (ATT_CTRL_MODE) and, for the PX4 cascade, the rate PID -> normalized torque."""
        bus = self.bus
        sp = bus.attitude_setpoint
        if sp is None or not self._flying():
            bus.torque_setpoint = _NO_TORQUE
            return
        dt = 1.0 / CONTROL_HZ
        landed = bus.vehicle_status.landed
        if isinstance(sp, RatesSetpoint):
            torque = self.control.rates(sp.rates_frd_rad_s, bus.estimate, dt, landed)
            thrust = -sp.thrust_body[2]
        else:
            torque = self.control.attitude(sp, bus.estimate, dt, landed)
            thrust = self.control.collective(sp, bus.estimate, bus.control_mode.position_enabled)
        bus.torque_setpoint = TorqueThrustSetpoint(t_us, torque, thrust)
        bus.rates_setpoint = RatesSetpoint(t_us, self.control.rates_sp, sp.thrust_body)

    def task_mixer(self, t_us: int) -> None:
        bus = self.bus
        if not bus.vehicle_status.armed:
            bus.actuator_outputs = ActuatorOutputs(t_us, IDLE_OUTPUTS.controls, False)
            return
        if not self._flying():
            bus.actuator_outputs = ActuatorOutputs(t_us, self.control.mix(_ZERO3, 0.0, True), True)
            return
        ts = bus.torque_setpoint
        bus.actuator_outputs = ActuatorOutputs(t_us, self.control.mix(ts.torque_norm, ts.thrust_norm, True), True)

    # -- debug: ground truth as the estimate (--truth) ------------------------------
    def _truth_estimate(self, est):
        m = self.bus.truth
        q = tuple(m.attitude_quaternion)
        roll, pitch, yaw = quat_to_euler(q)
        prev = self.bus.estimate  # the frame of the last published estimate
        ned = self.frame.to_local(prev, m.lat * 1e-7, m.lon * 1e-7, m.alt * 1e-3) if est.global_valid else est.pos_ned_m
        return replace(est, q_wxyz=q, rates_frd_rad_s=(m.rollspeed, m.pitchspeed, m.yawspeed), roll_rad=roll,
                       pitch_rad=pitch, yaw_rad=yaw, pos_ned_m=ned, vel_ned_m_s=(m.vx * 0.01, m.vy * 0.01, m.vz * 0.01),
                       attitude_valid=True)

    # -- log row -------------------------------------------------------------------
    def log_row(self):
        bus = self.bus
        e = bus.estimate
        sp = bus.trajectory_setpoint
        att = bus.attitude_setpoint
        q = att.q_d_wxyz if isinstance(att, AttitudeSetpoint) else (NAN, NAN, NAN, NAN)
        ts = bus.torque_setpoint
        rates = bus.rates_setpoint
        vs = bus.vehicle_status
        mode = self.commander.mode
        return (self.time_us, *e.pos_ned_m, *e.vel_ned_m_s, *e.q_wxyz, *e.rates_frd_rad_s,
                *sp.pos_ned_m, *sp.vel_ned_m_s, sp.yaw_rad, *q, ts.thrust_norm,
                *(rates.rates_frd_rad_s if rates is not None else _ZERO3), *ts.torque_norm,
                *bus.actuator_outputs.controls, float(vs.armed), float(mode.main), float(mode.sub), float(vs.landed))


def _yaw_quat(yaw: float):
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
