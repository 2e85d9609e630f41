"""Closed-loop step experiments in lockstep MIL: the firmware's own core (tools.mil.MilVehicle) and the plant.

Timeline of one run (vehicle time), the same for every controller:

    t = 1 s       arm, AUTO.TAKEOFF to ``alt_m`` (the firmware's takeoff mode, PX4 cascade gains of the run)
    t = T_HOLD    OFFBOARD hold: a position setpoint at the hover point (x, y, z axes), or an attitude
                  setpoint (level, yaw held, the hover thrust the position loop had found) for roll,
                  pitch and yaw - that drives the firmware's attitude stage directly. The constant
                  disturbance (wind, external torque) starts here.
    t = T_STEP    the step (T_HOLD + settle_s): position + size, or the angle + size
    t = T_STEP + record_s   end

Setpoints are re-sent every 100 ms of vehicle time (a companion computer's 10 Hz stream) as MAVLink
carries them (float32). The response is the plant's true state; metrics are `metrics.step_metrics`.

Controllers (`CONTROLLERS`): the attitude law is ATT_CTRL_MODE; "pd" variants are the same laws with
every integral gain of the chain zeroed (`INTEGRAL_PARAMS`: the PX4 rate-loop I's, the Euler PID's I's and
the position controller's velocity I's). PX4 bounds MPC_Z_VEL_I_ACC to [0.2, 3]; an analysis run may go
outside a parameter's range (the run's own registry widens it and the report says so); a tuner never does.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from fcuemu.fcu.control.attitude import euler_to_quat
from fcuemu.fcu.control.chain import MODE_ANGLE_PID
from fcuemu.fcu.topics import NAN, AttitudeSetpoint, TrajectorySetpoint
from fcuemu.sim.airframe import Airframe, load_airframe, with_motor_model

from ..mil import MilVehicle, f32
from ..scenario.assertions import quat_to_euler
from .metrics import control_effort, step_metrics

AXES = ("roll", "pitch", "yaw", "z", "x", "y")
ATTITUDE_AXES = ("roll", "pitch", "yaw")
# axis -> (default step (rad or m), settle_s, record_s)
AXIS_DEFAULTS = {
    "roll": (math.radians(10.0), 3.0, 3.0),
    "pitch": (math.radians(10.0), 3.0, 3.0),
    "yaw": (math.radians(30.0), 3.0, 4.0),
    "z": (2.0, 6.0, 8.0),
    "x": (2.0, 6.0, 10.0),
    "y": (2.0, 6.0, 10.0),
}
INTEGRAL_PARAMS = ("MC_ROLLRATE_I", "MC_PITCHRATE_I", "MC_YAWRATE_I", "EUL_ROLL_I", "EUL_PITCH_I", "EUL_YAW_I",
                   "ANG_KI", "MPC_XY_VEL_I_ACC", "MPC_Z_VEL_I_ACC")
# name -> (ATT_CTRL_MODE, integrators zeroed)
CONTROLLERS = {
    "pid": (0, False),          # PX4 cascade: quaternion P + rate PID, PX4 position PID
    "pd": (0, True),            # the same with every I gain zeroed
    "euler-pid": (1, False),    # seed 002 / 000 Euler-angle PID
    "euler-pd": (1, True),
    "backstepping": (2, False),  # seed 000 (no integral in the attitude law; position loop PX4's)
    "seed001-pid": (3, False),   # seed 001 controller.m's angle PID (Kd 4, Kp 3, Ki 5.5)
    "seed001-pd": (3, True),     # its PD
}
T_ARM_US = 1_000_000
T_HOLD_US = 8_000_000
STREAM_US = 100_000
PERIOD_US = 4000
PRE_S = 0.5


def controller_params(name: str) -> dict:
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r} (one of {', '.join(CONTROLLERS)})")
    mode, pd = CONTROLLERS[name]
    out = {"ATT_CTRL_MODE": mode}
    if pd:
        out.update({n: 0.0 for n in INTEGRAL_PARAMS})
    return out


def check_pd_params(controller: str, params: dict) -> None:
    """A pd variant stays a PD: an integral gain set on top of it is an error, never a silent PID."""
    if controller in CONTROLLERS and CONTROLLERS[controller][1]:
        bad = sorted(n for n in INTEGRAL_PARAMS if n in params and float(params[n]) != 0.0)
        if bad:
            raise ValueError(f"controller {controller} has every integral gain zeroed; "
                             f"{', '.join(f'{n}={params[n]:g}' for n in bad)} would make it a PID "
                             f"(use {controller.replace('pd', 'pid')} for that)")


def set_params(registry, params: dict, relax: bool = True) -> list[str]:
    """Set parameters; with relax, a value outside its range widens that registry's own bounds
    (this run only) instead of failing. Returns the names that needed it."""
    relaxed = []
    for name, value in params.items():
        d = registry.defs[name]
        if relax and d.type == "REAL32" and not d.min <= value <= d.max:
            registry.defs[name] = dataclasses.replace(d, min=min(d.min, value), max=max(d.max, value))
            relaxed.append(name)
        registry.set(name, value)
    return relaxed


def resolve_airframe(name: str, motor_model: str | None = None) -> Airframe:
    return with_motor_model(load_airframe(name), motor_model)


@dataclass
class StepConfig:
    axis: str
    controller: str = "pid"
    size: float | None = None          # rad (angles) or m; None = AXIS_DEFAULTS; z positive = up
    airframe: str = "luukkonen"
    motor_model: str | None = None     # None = the airframe's
    noise: bool = False
    seed: int = 0
    wind_ned_m_s: tuple = (0.0, 0.0, 0.0)
    torque_frd_nm: tuple = (0.0, 0.0, 0.0)
    alt_m: float = 5.0
    settle_s: float | None = None
    record_s: float | None = None
    params: dict = field(default_factory=dict)   # on top of the controller's (e.g. tuned gains)

    def __post_init__(self):
        if self.axis not in AXES:
            raise ValueError(f"unknown axis {self.axis!r} (one of {', '.join(AXES)})")
        check_pd_params(self.controller, self.params)
        d = AXIS_DEFAULTS[self.axis]
        self.size = d[0] if self.size is None else float(self.size)
        self.settle_s = d[1] if self.settle_s is None else float(self.settle_s)
        self.record_s = d[2] if self.record_s is None else float(self.record_s)
        controller_params(self.controller)

    @property
    def t_step_us(self) -> int:
        return T_HOLD_US + int(round(self.settle_s * 1e6 / PERIOD_US)) * PERIOD_US

    @property
    def t_end_us(self) -> int:
        return self.t_step_us + int(round(self.record_s * 1e6 / PERIOD_US)) * PERIOD_US

    @property
    def angle(self) -> bool:
        return self.axis in ATTITUDE_AXES

    def all_params(self) -> dict:
        p = controller_params(self.controller)
        p.update(self.params)
        return p


@dataclass
class StepResult:
    config: StepConfig
    t: np.ndarray            # s, relative to the step
    y: np.ndarray            # the axis' true value (rad, or m; z as height, up positive)
    ref: np.ndarray          # the setpoint
    u: np.ndarray            # motor commands (N x 4)
    metrics: dict
    relaxed: list
    ok: bool = True          # still in OFFBOARD at the end, no failsafe
    note: str = ""

    def summary(self) -> dict:
        return {"axis": self.config.axis, "controller": self.config.controller, **self.metrics,
                "relaxed_params": self.relaxed, "ok": self.ok, "note": self.note}


class StepExperiment:
    """One step run; `hover()` + `finish()` so a tuner can fly the hover once and branch (deepcopy)."""

    def __init__(self, cfg: StepConfig):
        self.cfg = cfg
        self.hold_pos = None
        self.hold_yaw = 0.0
        self.hold_thrust = 0.0

    # -- the hover part, shared by all candidates of a tuning run -------------------------------
    def hover(self, params: dict | None = None) -> MilVehicle:
        """Take off and hover with the run's parameters; at T_HOLD, switch to the OFFBOARD hold."""
        cfg = self.cfg
        p = cfg.all_params() if params is None else params
        inrange = {k: v for k, v in p.items() if not _out_of_range(k, v)}
        af = resolve_airframe(cfg.airframe, cfg.motor_model)
        v = MilVehicle(af, seed=cfg.seed, params=inrange, noise=cfg.noise)
        self.relaxed = set_params(v.params, {k: v_ for k, v_ in p.items() if k not in inrange})
        v.run_to(T_ARM_US)
        v.set_param("MIS_TAKEOFF_ALT", f32(cfg.alt_m))
        r1 = v.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, 0)
        r2 = v.command(mavlink.MAV_CMD_NAV_TAKEOFF)
        if r1 or r2:
            raise RuntimeError(f"arm / takeoff refused (MAV_RESULT {r1}, {r2})")
        v.run_to(T_HOLD_US)
        bus = v.fw.bus
        e = bus.estimate
        sp = bus.trajectory_setpoint.pos_ned_m
        self.hold_pos = tuple(s if s == s else p_ for s, p_ in zip(sp, e.pos_ned_m))
        self.hold_yaw = e.yaw_rad
        self.hold_thrust = bus.torque_setpoint.thrust_norm
        self._put(v, 0.0)
        res = v.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0)
        if res:
            raise RuntimeError(f"OFFBOARD refused (MAV_RESULT {res})")
        v.sim_rows.clear()  # the takeoff is not part of the result (and branches copy less)
        v.fcu_rows.clear()
        return v

    def _setpoint(self, fw, value: float):
        cfg = self.cfg
        t = fw.time_us
        if cfg.angle:
            r = value if cfg.axis == "roll" else 0.0
            p = value if cfg.axis == "pitch" else 0.0
            y = self.hold_yaw + (value if cfg.axis == "yaw" else 0.0)
            thr = self.hold_thrust
            if CONTROLLERS[cfg.controller][0] != MODE_ANGLE_PID:  # that law divides by the tilt itself
                thr /= math.cos(r) * math.cos(p)
            q = tuple(f32(c) for c in euler_to_quat(r, p, y))
            return AttitudeSetpoint(t, q, (0.0, 0.0, -f32(thr)), 0.0)
        x, y, z = self.hold_pos
        if cfg.axis == "x":
            x += value
        elif cfg.axis == "y":
            y += value
        else:
            z -= value  # z step up = NED z down
        return TrajectorySetpoint(t, (f32(x), f32(y), f32(z)), (NAN, NAN, NAN), (NAN, NAN, NAN), f32(self.hold_yaw), NAN)

    def _put(self, v: MilVehicle, value: float) -> None:
        v.fw.put_offboard(self._setpoint(v.fw, value))

    # -- the step ------------------------------------------------------------------------------------
    def finish(self, v: MilVehicle, params: dict | None = None) -> StepResult:
        """From the hover vehicle at T_HOLD: (new gains,) disturbance, settle, step, record, metrics."""
        cfg = self.cfg
        relaxed = list(getattr(self, "relaxed", []))
        if params:
            relaxed += set_params(v.params, params)
        if any(cfg.torque_frd_nm):
            v.plant.set_external_torque(cfg.torque_frd_nm)
        if any(cfg.wind_ned_m_s):
            v.set_wind(tuple(f32(w) for w in cfg.wind_ned_m_s))
        k0 = len(v.sim_rows)
        t = v.time_us
        while t < cfg.t_end_us:
            value = cfg.size if t >= cfg.t_step_us else 0.0
            self._put(v, value)
            nxt = min(t + STREAM_US, cfg.t_end_us)
            if t < cfg.t_step_us < nxt:
                nxt = cfg.t_step_us
            v.run_to(nxt)
            t = v.time_us
        return self._result(v, k0, relaxed)

    def run(self) -> StepResult:
        return self.finish(self.hover())

    def _result(self, v: MilVehicle, k0: int, relaxed: list) -> StepResult:
        cfg = self.cfg
        sim, fcu = v.arrays()
        t_step = cfg.t_step_us / 1e6
        tt = sim["t_us"] / 1e6
        keep = tt >= t_step - PRE_S
        keep[:k0] = False
        t = tt[keep] - t_step
        roll, pitch, yaw = quat_to_euler(sim["qw"], sim["qx"], sim["qy"], sim["qz"])
        if cfg.axis == "roll":
            y, ref0 = roll, 0.0
        elif cfg.axis == "pitch":
            y, ref0 = pitch, 0.0
        elif cfg.axis == "yaw":
            y = self.hold_yaw + (yaw - self.hold_yaw + math.pi) % (2 * math.pi) - math.pi
            ref0 = self.hold_yaw
        elif cfg.axis == "z":
            y, ref0 = -sim["z"], -self.hold_pos[2]
        else:
            i = 0 if cfg.axis == "x" else 1
            y, ref0 = sim[cfg.axis], self.hold_pos[i]
        y = y[keep]
        ref = np.where(t >= 0.0, ref0 + cfg.size, ref0)
        u = np.stack([sim[f"u{i}"] for i in range(1, 5)], axis=1)[keep]
        m = step_metrics(t, y, 0.0, reference=ref0 + cfg.size, reference_before=ref0)
        m.update(control_effort(t, u, 0.0))
        m["pre_step_error"] = float(ref0 - np.mean(y[t < 0.0]))
        mode = v.fw.commander.mode.name
        ok = mode == "OFFBOARD" and v.fw.commander.armed
        note = "" if ok else f"ended in {mode}{'' if v.fw.commander.armed else ', disarmed'}"
        grounded = np.nonzero(sim["on_ground"][k0:] > 0.5)[0]
        if len(grounded):  # fell out of the hover: whatever the metrics say, the run failed
            ok = False
            t_hit = tt[k0 + grounded[0]] - t_step
            note = "; ".join(x for x in (f"hit the ground {t_hit:+.2f} s from the step", note) if x)
        return StepResult(cfg, t, y, ref, u, m, relaxed, ok, note)


def _out_of_range(name: str, value) -> bool:
    from fcuemu.fcu.params.registry import all_definitions

    d = all_definitions()[name]
    return d.type == "REAL32" and not d.min <= value <= d.max


def run_step(cfg: StepConfig) -> StepResult:
    return StepExperiment(cfg).run()


def branch(v: MilVehicle) -> MilVehicle:
    """An independent copy of a vehicle (firmware, plant, logs) to continue from the same state.
    The airframe, the plant's equations and the wire converters (immutable, or caches) are shared."""
    from ..mil import Wire

    shared = [v.airframe, v.plant.airframe, v.plant.model]
    shared += [x for x in vars(v).values() if isinstance(x, Wire)]
    return copy.deepcopy(v, {id(x): x for x in shared})
