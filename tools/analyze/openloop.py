"""Seed 001's open-loop study: rotor-speed (voltage) steps from hover, no controller, through the replay path.

Each study is a rotor-speed command history fed to `tools.replay.replay` (the plant alone, airborne,
noise off), so what is shown is exactly what `fcuemu replay` would produce for that CSV. Beside the
nonlinear response, the hover linearisation (`linear_plant.linearise_plant`) predicts the same output: the
open-loop Gr, Gp, Gz of seed 001 (double integrators behind the motor lag; z with the linear drag).

Studies (PX4 motor order; "+ d %" is a step of d % of the hover speed):
  collective   every rotor + d %                      -> climb (Gz)
  roll         the roll pair differentially +- d %     -> roll angle (Gr)
  pitch        the pitch pair differentially +- d %    -> pitch angle (Gp)
  yaw          the CCW pair +d %, the CW pair -d %     -> yaw angle
  seed001      seed 001 simulate.m's input(): 700 rad/s, its rotors 1 and 3 + 150 rad/s
               (PX4 motors 2 and 1 on the seed001 airframe), from rest at those speeds
With the DC motor model the commands are armature voltages (V = V_max w_cmd / w_max): a voltage step.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal

from fcuemu.sim.airframe import Airframe

from ..replay import replay
from .linear_plant import firmware_params, linearise_plant

STUDIES = ("collective", "roll", "pitch", "yaw", "seed001")
OUTPUT = {"collective": "alt", "roll": "roll", "pitch": "pitch", "yaw": "yaw", "seed001": "alt"}
_COLS = ("t", "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r",
         "roll", "pitch", "yaw", "w1", "w2", "w3", "w4")


def step_pattern(af: Airframe, study: str) -> np.ndarray:
    """Per-rotor step direction (+1 / -1 / 0) for a study (PX4 order)."""
    if study == "collective":
        return np.ones(4)
    if study == "roll":   # roll torque = -y T: rotors on the left (y < 0) up, right down -> positive roll
        return np.array([-math.copysign(1.0, r.y_m) if abs(r.y_m) > 1e-9 else 0.0 for r in af.rotors])
    if study == "pitch":  # pitch torque = +x T: front up -> nose up
        return np.array([math.copysign(1.0, r.x_m) if abs(r.x_m) > 1e-9 else 0.0 for r in af.rotors])
    if study == "yaw":    # yaw torque = spin kq w^2: CCW (spin +1) up -> positive yaw
        return np.array([float(r.spin) for r in af.rotors])
    raise ValueError(f"unknown study {study!r}")


def run_study(af: Airframe, study: str, delta_pct: float = 5.0, duration_s: float = 2.0, t_step_s: float = 0.2,
              dt_s: float = 0.004) -> dict:
    """One open-loop study: replay rows, the nonlinear response and the linear prediction."""
    n = int(round(duration_s / dt_s))
    t = np.arange(n + 1) * dt_s
    reg = firmware_params(af)
    lp = linearise_plant(af, reg)
    w_h = np.array(lp.hover.w_cmd0)
    if study == "seed001":
        base = np.full(4, 700.0)
        w_step = base.copy()
        for px4_idx, r in enumerate(af.rotors):
            if r.seed_number in (1, 3):
                w_step[px4_idx] += 150.0
        w0 = w_step  # simulate.m starts at its input's speeds: the "step" is from t = 0
        pattern = w_step - w_h
        cmds = [w_step for _ in t]
        t_step_s = 0.0
    else:
        pattern = step_pattern(af, study) * w_h * delta_pct / 100.0
        w0 = w_h
        cmds = [w_h + (pattern if tk >= t_step_s - 1e-9 else 0.0) for tk in t]
    rows = [(float(tk), tuple(float(v) for v in c)) for tk, c in zip(t, cmds)]
    if study == "seed001":
        rows[0] = (0.0, tuple(float(v) for v in w0))
    out = np.array(replay(af, rows, ground=False), dtype=float)
    res = {c: out[:, i] for i, c in enumerate(_COLS)}
    res["alt"] = -res["z"]
    # linear prediction from hover, same command deviation (rotor speed commands)
    du = np.array([np.asarray(c) - w_h for c in cmds])
    x0 = np.zeros(lp.A.shape[0])
    if study == "seed001":  # rotors already at the step speeds at t = 0
        x0[lp.index("w1"):lp.index("w4") + 1] = w0 - w_h
    key = OUTPUT[study]
    sign, name = (-1.0, "z") if key == "alt" else (1.0, key)
    C = np.zeros((1, lp.A.shape[0]))
    C[0, lp.index(name)] = sign
    if lp.A.shape[0] > 16:  # DC currents: start at their equilibrium for the initial speeds
        x0 = _dc_initial(lp, x0)
    _, y_lin, _ = signal.lsim((lp.A, lp.B_w, C, np.zeros((1, 4))), du, t, X0=x0, interp=False)
    y = res[key] - (res[key][0] if key != "alt" else res["alt"][0])
    return {"study": study, "t": t, "y": y, "y_linear": np.asarray(y_lin), "output": key, "rows": rows,
            "response": res, "delta_pct": delta_pct, "t_step_s": t_step_s, "w_hover": w_h,
            "w_step": (w_h + pattern) if study != "seed001" else w0,
            "summary": _summary(t, y, np.asarray(y_lin), t_step_s, key)}


def _dc_initial(lp, x0):
    """Armature currents of the linear DC model at the initial rotor speed deviations (steady load)."""
    idx_w = [lp.index(f"w{k}") for k in range(1, 5)]
    idx_i = [lp.index(f"i{k}") for k in range(1, 5)]
    A = lp.A
    for iw, ii in zip(idx_w, idx_i):
        # rotor speed row: dw = A[iw, iw] w + A[iw, ii] i = 0 in steady state
        if A[iw, ii] != 0.0:
            x0[ii] = -A[iw, iw] * x0[iw] / A[iw, ii]
    return x0


def _summary(t, y, y_lin, t_step_s: float, key: str) -> dict:
    unit = "deg" if key in ("roll", "pitch", "yaw") else "m"
    k = (lambda v: math.degrees(v)) if unit == "deg" else (lambda v: v)
    out = {"unit": unit}
    for ts in (0.5, 1.0, 2.0):
        i = int(np.searchsorted(t, t_step_s + ts))
        if i < len(t):
            out[f"at_{ts:g}s"] = k(float(y[i]))
            out[f"linear_at_{ts:g}s"] = k(float(y_lin[i]))
    small = t <= t_step_s + 0.5
    span = max(1e-12, float(np.max(np.abs(y[small]))))
    out["linear_vs_replay_pct_first_0_5s"] = float(np.max(np.abs(y[small] - y_lin[small])) / span * 100.0)
    return out
