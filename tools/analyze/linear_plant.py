"""The plant at hover, linearised by central differences of `sim.dynamics.derivatives` and the firmware's mixer.

`linearise_plant`: the level hover (the collective whose rotor speeds carry the weight, found by bisection
through the firmware's mixer), A and B of the full state there (17 states, 21 with the DC motor model's
armature currents), reduced to small-angle coordinates: (roll, pitch, yaw) = 2 (qx, qy, qz), qw held.
Its inputs are the normalised (roll, pitch, yaw torque, collective thrust) the controllers output, mapped
to rotor speed commands by the firmware's mixer (`ControlChain.mix`) and the plant's command map
(`sim.motors.commands_from_controls`), linearised too. `analytic_plant` is the textbook hover model
set beside it in the report.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from fcuemu.fcu.control.chain import ControlChain
from fcuemu.fcu.params import ParamRegistry
from fcuemu.sim.airframe import Airframe
from fcuemu.sim.dynamics import (N_STATE, P, QX, QY, QZ, VZ, W1, Model, dc_current_rates, derivatives, rest_state)
from fcuemu.sim.motors import commands_from_controls

from ..airframes import fcu_defaults
from .experiments import controller_params, set_params
from .lti import jacobian

RED_NAMES = ("x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "p", "q", "r", "w1", "w2", "w3", "w4")
INPUT_NAMES = ("roll_torque", "pitch_torque", "yaw_torque", "thrust")
AXIS_INDEX = {"roll": 0, "pitch": 1, "yaw": 2}


@dataclass
class HoverPoint:
    x0: list                 # 17-state (sim.dynamics order)
    w_cmd0: tuple            # rad/s
    i0: tuple                # DC armature currents (A), () for the lag model
    u0: tuple                # the firmware's motor outputs at hover (0..1)
    thrust0: float           # normalised collective


def firmware_params(af: Airframe, controller: str = "pid", extra: dict | None = None) -> ParamRegistry:
    """The registry the firmware would fly with on this airframe (defaults + controller + extra)."""
    reg = ParamRegistry()
    reg.set_defaults(fcu_defaults(af))
    p = controller_params(controller)
    p.update(extra or {})
    set_params(reg, p)
    return reg


def _input_map(chain: ControlChain, af: Airframe, v: np.ndarray) -> list:
    """Normalised (roll, pitch, yaw, thrust) -> rotor speed commands, through the firmware's mixer and the
    plant's command map: the path a controller output takes."""
    u = chain.mix((float(v[0]), float(v[1]), float(v[2])), float(v[3]), True)
    return list(commands_from_controls(u, True, af.omega_min_rad_s, af.omega_max_rad_s))


def hover_point(af: Airframe, params: ParamRegistry, model: Model) -> HoverPoint:
    """Level hover at rest: the collective whose rotor speeds carry the weight (solved through the mixer)."""
    chain = ControlChain(params)
    g = model.gravity_m_s2
    x_rest = rest_state((0.0, 0.0, -10.0), 0.0)

    def vz_dot(thr: float, w_cmd=None) -> float:
        w = w_cmd or _input_map(chain, af, np.array([0.0, 0.0, 0.0, thr]))
        ws = _steady_speeds(model, w)
        x = x_rest[:W1] + ws
        return derivatives(x, w, model, (0.0, 0.0, 0.0), _steady_currents(model, ws))[VZ]

    lo, hi = 0.05, 1.0
    for _ in range(80):  # bisection: vz_dot(thr) decreases with thrust
        mid = 0.5 * (lo + hi)
        if vz_dot(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    thr = 0.5 * (lo + hi)
    w_cmd = tuple(_input_map(chain, af, np.array([0.0, 0.0, 0.0, thr])))
    ws = _steady_speeds(model, w_cmd)
    u = tuple(chain.mixer.u)
    del g
    return HoverPoint(x_rest[:W1] + ws, w_cmd, tuple(_steady_currents(model, ws) or ()), u, thr)


def _steady_speeds(model: Model, w_cmd) -> list:
    if model.dc is None:
        return [float(w) for w in w_cmd]
    wm = model.omega_max_rad_s
    return [model.dc.steady_speed(v * c / wm, k) for v, c, k in zip(model.dc_supply_v, w_cmd, model.kq)]


def _steady_currents(model: Model, ws) -> list | None:
    if model.dc is None:
        return None
    return [model.dc.steady_current(w, k) for w, k in zip(ws, model.kq)]


@dataclass
class LinearPlant:
    """Continuous small-signal model at hover in reduced coordinates."""
    A: np.ndarray
    B_w: np.ndarray          # per rotor speed command (rad/s)
    B: np.ndarray            # per normalised (roll, pitch, yaw torque, thrust): B_w @ V
    V: np.ndarray            # d w_cmd / d (normalised inputs), the mixer's linearisation
    names: tuple
    hover: HoverPoint
    A_full: np.ndarray       # the 17 (21) state Jacobians before the reduction
    B_full: np.ndarray

    def index(self, name: str) -> int:
        return self.names.index(name)


def full_derivatives(model: Model):
    """x_dot of the full state (17, or 21 with the DC currents appended) as a function of (x, w_cmd)."""
    def fun(xf, w):
        x = list(xf[:N_STATE])
        if model.dc is None:
            return derivatives(x, list(w), model)
        cur = list(xf[N_STATE:])
        return derivatives(x, list(w), model, (0.0, 0.0, 0.0), cur) + dc_current_rates(x, list(w), model, cur)
    return fun


def linearise_plant(af: Airframe, params: ParamRegistry, model: Model | None = None) -> LinearPlant:
    model = model or Model(af)
    hp = hover_point(af, params, model)
    fun = full_derivatives(model)
    xf0 = np.array(hp.x0 + list(hp.i0), dtype=float)
    c0 = np.array(hp.w_cmd0, dtype=float)
    A_full = jacobian(lambda x: fun(x, c0), xf0)
    B_full = jacobian(lambda c: fun(xf0, c), c0)
    n_full = len(xf0)
    extra = n_full - N_STATE
    names = RED_NAMES + tuple(f"i{k}" for k in range(1, extra + 1))
    # reduction: reduced -> full (T), full -> reduced (Pm); attitude = 2 q_xyz at q = identity
    T = np.zeros((n_full, len(names)))
    Pm = np.zeros((len(names), n_full))
    full_of = list(range(0, 6)) + [QX, QY, QZ] + list(range(P, n_full))
    for r_, f_ in enumerate(full_of):
        scale = 2.0 if f_ in (QX, QY, QZ) else 1.0
        T[f_, r_] = 1.0 / scale
        Pm[r_, f_] = scale
    A = _clean(Pm @ A_full @ T)
    B_w = _clean(Pm @ B_full)
    chain = ControlChain(params)
    V = jacobian(lambda v: _input_map(chain, af, v), np.array([0.0, 0.0, 0.0, hp.thrust0]), 1e-6)
    return LinearPlant(A, B_w, _clean(B_w @ V), V, names, hp, A_full, B_full)


def _clean(m: np.ndarray, rel: float = 1e-9) -> np.ndarray:
    """Zero the finite-difference noise: entries below rel times the matrix' largest."""
    m = np.array(m, dtype=float)
    m[np.abs(m) < rel * max(1e-300, float(np.max(np.abs(m))))] = 0.0
    return m


def analytic_plant(af: Airframe, axis: str, lp: LinearPlant) -> tuple:
    """The textbook hover model (zeros, poles, gain) of an axis, normalised input: seed 001's Gr/Gp
    (1 / (I s^2)) and Gz (k / s^2), with the motor lag 1 / (tau s + 1) and linear drag A / m (z)."""
    chain = ControlChain(firmware_params(af))
    alloc = chain.mixer.alloc
    tau = af.motor_tau_s
    if axis == "z":
        drag = af.drag_linear_kg_s[2] / af.mass_kg if (af.effects.drag and any(af.drag_linear_kg_s)) else 0.0
        k = alloc.thrust_per_unit / af.mass_kg / tau
        return np.array([]), np.array([0.0, -drag, -1.0 / tau]), k
    j = AXIS_INDEX[axis]
    inertia = af.inertia_kg_m2[j]
    k = alloc.torque_per_unit[j] / inertia / tau
    del lp
    return np.array([]), np.array([0.0, 0.0, -1.0 / tau]), k


def replace_airframe_motor(af: Airframe, motor_model: str) -> Airframe:
    return dataclasses.replace(af, motor_model=motor_model)
