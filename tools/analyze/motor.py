"""The DC motor of seed 001 (voltage -> speed, back-EMF, armature time constant): step responses.

Three computations of the same voltage step, per rotor (the airframe's first rotor's prop load):
  ode    the full two-state motor (armature current and speed) solved by scipy's stiff Radau at tight
         tolerances - the reference;
  plant  the flight plant (`sim.plant.Plant` with ``model = "dc"``) stepping at its physics step, the
         command given as a rotor-speed command (the ESC maps it to V = V_max w_cmd / w_max);
  lag    the default first-order lag (motor_tau_s) for the same speed command, for comparison.
Steps: from rest to the hover command ("spin-up"), and hover -> hover + 10 % of the command ("small").
Reported: electrical and mechanical time constants (eigenvalues of the motor linearised at hover),
10-90 % rise and 2 % settling of the speed, the steady speed against the command (the static map of
the DC model is not exactly w = u w_max), and the plant-vs-ODE error.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.integrate import solve_ivp

from fcuemu.sim.airframe import Airframe
from fcuemu.sim.dynamics import rest_state
from fcuemu.sim.motors import dc_derivatives
from fcuemu.sim.plant import Plant, PlantConfig

from .metrics import step_metrics


def motor_step(af: Airframe, w_from: float, w_to: float, duration_s: float = 0.3, physics_dt_us: int = 4000) -> dict:
    """Speed-command step w_from -> w_to (rad/s) at t = 0 for the DC model (ODE and plant) and the lag model."""
    if af.dc_motor is None:
        raise ValueError(f"airframe {af.name} has no [motors.dc] constants (seed001 has them)")
    dc = af.dc_motor
    kq = af.rotors[0].kq_nm_per_rad2_s2
    jr = af.rotor_inertia_kg_m2
    v_max = dc.supply_v(kq, af.omega_max_rad_s)
    v0, v1 = v_max * w_from / af.omega_max_rad_s, v_max * w_to / af.omega_max_rad_s
    wss0 = dc.steady_speed(v0, kq)
    y0 = [dc.steady_current(wss0, kq), wss0]
    n = int(round(duration_s * 1e6 / physics_dt_us))
    t = np.arange(n + 1) * physics_dt_us * 1e-6
    t_fine = np.linspace(0.0, duration_s, 3001)
    sol = solve_ivp(lambda _t, y: dc_derivatives(y[0], y[1], v1, dc, kq, jr), (0.0, duration_s), y0,
                    method="Radau", rtol=1e-10, atol=1e-9, t_eval=np.union1d(t, t_fine), dense_output=False)
    ts, iw = sol.t, sol.y
    ode_w = np.interp(t, ts, iw[1])
    out = {"t": t, "t_fine": ts, "ode_w": iw[1], "ode_i": iw[0], "v_from": v0, "v_to": v1, "v_max": v_max,
           "w_cmd_from": w_from, "w_cmd_to": w_to}
    for model in ("dc", "lag"):
        a = dataclasses.replace(af, motor_model=model,
                                effects=dataclasses.replace(af.effects, motor_lag=True, gyroscopic=False))
        p = Plant(a, PlantConfig(noise=False, ground=False, physics_dt_us=physics_dt_us))
        w_init = wss0 if model == "dc" else w_from
        p.set_state(rest_state((0.0, 0.0, -100.0), 0.0, (w_init,) * 4))
        p.set_rotor_speed_command((w_to,) * 4)
        ws, cur = [p.x[13]], [p.motor_current_a[0]]
        for _ in range(n):
            p.step(physics_dt_us)
            ws.append(p.x[13])
            cur.append(p.motor_current_a[0])
        out[f"{model}_w"] = np.array(ws)
        if model == "dc":
            out["dc_i"] = np.array(cur)
    out["plant_vs_ode_max_rad_s"] = float(np.max(np.abs(out["dc_w"] - ode_w)))
    out["plant_vs_ode_pct"] = 100.0 * out["plant_vs_ode_max_rad_s"] / max(1e-9, abs(ode_w[-1] - ode_w[0]))
    tau_e, tau_m = dc.time_constants(dc.steady_speed(v1, kq), kq, jr)
    out["tau_electrical_s"], out["tau_mechanical_s"] = tau_e, tau_m
    for key, w in (("ode", iw[1]), ("lag", out["lag_w"])):
        tt = ts if key == "ode" else t
        m = step_metrics(np.concatenate([[-1e-3], tt]), np.concatenate([[w[0]], w]), 0.0)
        out[f"{key}_metrics"] = {k: m[k] for k in ("rise_time_s", "settling_time_s", "overshoot_pct", "y_final")}
    out["steady_speed_rad_s"] = dc.steady_speed(v1, kq)
    out["steady_vs_command_pct"] = 100.0 * (out["steady_speed_rad_s"] - w_to) / w_to
    return out


def static_curve(af: Airframe, n: int = 51) -> dict:
    """Steady speed against the normalised command u for the DC model, and the lag model's u w_max."""
    dc = af.dc_motor
    kq = af.rotors[0].kq_nm_per_rad2_s2
    v_max = dc.supply_v(kq, af.omega_max_rad_s)
    u = np.linspace(0.0, 1.0, n)
    w = np.array([dc.steady_speed(v_max * x, kq) for x in u])
    dev = (w - u * af.omega_max_rad_s) / af.omega_max_rad_s * 100.0
    return {"u": u, "w_dc": w, "w_lag": u * af.omega_max_rad_s, "max_dev_pct_of_wmax": float(np.max(np.abs(dev)))}


def study(af: Airframe) -> dict:
    w_h = af.hover_omega_rad_s()
    spin = motor_step(af, 0.0, w_h, 0.4)
    small = motor_step(af, w_h, min(af.omega_max_rad_s, 1.1 * w_h), 0.3)
    return {"spin_up": spin, "small": small, "static": static_curve(af), "w_hover": w_h,
            "dc": dataclasses.asdict(af.dc_motor), "motor_tau_s": af.motor_tau_s,
            "rotor_inertia_kg_m2": af.rotor_inertia_kg_m2, "kq": af.rotors[0].kq_nm_per_rad2_s2,
            "no_load_speed_rad_s": spin["v_max"] / af.dc_motor.ke_v_s_per_rad, "inf": math.inf}
