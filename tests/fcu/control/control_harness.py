"""Closed-loop harness for the control tests and tuning: ControlChain + sim.plant with true state.

No estimator: the Estimate is built from the plant's truth (what an ideal estimator gives),
so these runs test the control laws alone. One control step = 4 ms (250 Hz); the outputs
computed from the state at t act over [t, t + 4 ms] (lockstep's one-period delay).
"""

from __future__ import annotations

import math

from fcuemu.fcu.control.chain import ControlChain
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.topics import AttitudeSetpoint, Estimate, TrajectorySetpoint
from fcuemu.sim.airframe import load_airframe
from fcuemu.sim.dynamics import body_to_world, euler_from_quat
from fcuemu.sim.plant import Plant, PlantConfig
from fcuemu.tools.airframes import airframe_params_from

DT_US = 4000
DT = DT_US * 1e-6
AIRFRAMES = ("luukkonen", "seed000", "seed001", "seed003")


def make_params(airframe: str, overrides: dict | None = None) -> ParamRegistry:
    p = ParamRegistry()
    p.set_defaults(airframe_params_from(load_airframe(airframe)))
    for k, v in (overrides or {}).items():
        p.set(k, v)
    return p


def estimate_from(plant: Plant) -> Estimate:
    t = plant.truth()
    q = t.q_wxyz
    r, p, y = euler_from_quat(*q)
    f = body_to_world(*q, *t.accel_frd_m_s2)
    g = plant.config.gravity_m_s2
    return Estimate(t.time_us, q, t.rates_frd_rad_s, r, p, y, t.pos_ned_m, t.vel_ned_m_s,
                    (f[0], f[1], f[2] + g), attitude_valid=True, local_valid=True)


class Run:
    """Fly ``airframe`` from a hover at ``start`` (NED) with the chain; log every step."""

    def __init__(self, airframe: str, overrides: dict | None = None, start=(0.0, 0.0, -10.0),
                 yaw: float = 0.0, pos_div: int = 1, wind=(0.0, 0.0, 0.0)):
        self.af = load_airframe(airframe)
        self.params = make_params(airframe, overrides)
        self.chain = ControlChain(self.params)
        self.plant = Plant(self.af, PlantConfig(seed=0, noise=False, ground=False,
                                                initial_pos_ned_m=start, initial_yaw_rad=yaw,
                                                wind_ned_m_s=wind))
        x = self.plant.x
        w_h = self.af.hover_omega_rad_s()
        x[13:17] = [w_h] * 4
        self.plant.set_state(x)
        self.pos_div = pos_div
        self.att_sp = None
        self.k = 0
        self.log = []   # (t, pos, vel, euler, rates, u, att_sp)

    def step(self, sp: TrajectorySetpoint | None = None, att_sp: AttitudeSetpoint | None = None,
             rates_sp=None, thrust: float | None = None):
        est = estimate_from(self.plant)
        ch = self.chain
        if rates_sp is not None:
            t = ch.rates(rates_sp, est, DT)
            u = ch.mix(t, thrust)
        else:
            if att_sp is None:
                if self.att_sp is None or self.k % self.pos_div == 0:
                    self.att_sp = ch.position(sp, est, DT * self.pos_div)
                att_sp = self.att_sp
            t = ch.attitude(att_sp, est, DT)
            u = ch.mix(t, -att_sp.thrust_body[2] if thrust is None else thrust)
        self.plant.set_actuators(u, True)
        self.plant.step(DT_US)
        self.k += 1
        self.log.append((self.k * DT, est.pos_ned_m, est.vel_ned_m_s,
                         (est.roll_rad, est.pitch_rad, est.yaw_rad), est.rates_frd_rad_s, u))
        return u

    def fly(self, seconds: float, **kw):
        for _ in range(int(round(seconds / DT))):
            self.step(**kw)
        return self

    def series(self, what: str, i: int):
        idx = {"pos": 1, "vel": 2, "euler": 3, "rates": 4, "u": 5}[what]
        return [row[idx][i] for row in self.log]

    def series_u(self):
        return [row[5] for row in self.log]

    @property
    def t(self):
        return [row[0] for row in self.log]


def step_metrics(t, y, y0: float, y1: float, t0: float = 0.0, band: float = 0.05):
    """Overshoot (fraction of the step), 10-90 % rise time, settling time (into +-band of the
    step, staying there) and final error; t relative to t0."""
    span = y1 - y0
    s = [(ti - t0, (yi - y0) / span) for ti, yi in zip(t, y) if ti >= t0]
    over = max(0.0, max(v for _, v in s) - 1.0)
    t10 = next((ti for ti, v in s if v >= 0.1), math.inf)
    t90 = next((ti for ti, v in s if v >= 0.9), math.inf)
    settle = 0.0
    for ti, v in s:
        if abs(v - 1.0) > band:
            settle = ti
    return {"overshoot": over, "rise": t90 - t10, "settle": settle, "final_err": abs(s[-1][1] - 1.0) * abs(span)}
