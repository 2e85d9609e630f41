"""The DC motor model (seed 001) and the external-torque disturbance hook of the plant."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fcuemu.sim.airframe import AirframeError, load_airframe, parse_airframe
from fcuemu.sim.dynamics import P, Q, R, W1, rest_state
from fcuemu.sim.motors import DcMotorParams, dc_derivatives, dc_step
from fcuemu.sim.plant import Plant, PlantConfig


def _dc_airframe(name="seed001"):
    return dataclasses.replace(load_airframe(name), motor_model="dc")


def test_stock_default_stays_the_first_order_lag():
    af = load_airframe("seed001")
    assert af.motor_model == "lag" and af.dc_motor is not None
    assert all(load_airframe(n).motor_model == "lag" for n in ("luukkonen", "seed000", "seed003"))
    p = Plant(af, PlantConfig(noise=False, ground=False))
    assert p.model.dc is None and p.motor_current_a == (0.0, 0.0, 0.0, 0.0)


def test_full_command_settles_at_omega_max_and_the_static_map():
    af = _dc_airframe()
    dc, kq = af.dc_motor, af.rotors[0].kq_nm_per_rad2_s2
    v_max = dc.supply_v(kq, af.omega_max_rad_s)
    assert 9.0 < v_max < 12.6  # a 3S pack / seed 001's boost converter
    assert dc.steady_speed(v_max, kq) == pytest.approx(af.omega_max_rad_s, rel=1e-12)
    w = dc.steady_speed(0.5 * v_max, kq)
    assert 0.5 * af.omega_max_rad_s < w < 0.56 * af.omega_max_rad_s  # near-proportional (back-EMF dominated)
    i = dc.steady_current(w, kq)
    di, dw = dc_derivatives(i, w, 0.5 * v_max, dc, kq, af.rotor_inertia_kg_m2)
    assert abs(di) < 1e-6 and abs(dw) < 1e-6
    tau_e, tau_m = dc.time_constants(w, kq, af.rotor_inertia_kg_m2)
    assert tau_e == pytest.approx(dc.inductance_h / dc.resistance_ohm, rel=0.02)
    assert 0.01 < tau_m < 0.1


def test_plant_dc_step_matches_the_stiff_ode():
    af = _dc_airframe()
    dc, kq, jr = af.dc_motor, af.rotors[0].kq_nm_per_rad2_s2, af.rotor_inertia_kg_m2
    p = Plant(af, PlantConfig(noise=False, ground=False))
    w_h = af.hover_omega_rad_s()
    p.set_state(rest_state((0.0, 0.0, -50.0), 0.0, (w_h,) * 4))
    i0 = p.motor_current_a[0]
    assert i0 == pytest.approx(dc.steady_current(w_h, kq))
    w_cmd = 1.2 * w_h
    p.set_rotor_speed_command((w_cmd,) * 4)
    t = np.arange(1, 76) * 0.004
    ws = []
    for _ in t:
        p.step(4000)
        ws.append(p.x[W1])
    volts = p.model.dc_supply_v[0] * w_cmd / af.omega_max_rad_s
    sol = solve_ivp(lambda _t, y: dc_derivatives(y[0], y[1], volts, dc, kq, jr), (0, t[-1]), [i0, w_h],
                    method="Radau", rtol=1e-10, atol=1e-10, t_eval=t)
    assert np.max(np.abs(np.array(ws) - sol.y[1])) < 1e-3 * (sol.y[1][-1] - w_h)
    assert p.motor_current_a[0] == pytest.approx(sol.y[0][-1], rel=1e-3)


def test_dc_step_is_exact_for_a_linear_motor():
    dc = DcMotorParams(0.5, 1e-3, 0.02, 0.02, 1e-4)
    i, w = 0.0, 0.0
    for _ in range(10):
        i, w = dc_step(i, w, 6.0, 0.01, dc, 0.0, 1e-4)  # kq = 0: linear, the step is the exact solution
    sol = solve_ivp(lambda _t, y: dc_derivatives(y[0], y[1], 6.0, dc, 0.0, 1e-4), (0, 0.1), [0.0, 0.0],
                    method="Radau", rtol=1e-12, atol=1e-12)
    assert w == pytest.approx(sol.y[1][-1], rel=1e-7) and i == pytest.approx(sol.y[0][-1], rel=1e-6)


def test_dc_model_needs_its_constants():
    raw = {"frame": "+", "body": {"mass_kg": 1.0, "inertia_kg_m2": [0.01, 0.01, 0.02]},
           "motors": {"omega_max_rad_s": 1000.0, "rotor_inertia_kg_m2": 3e-5, "model": "dc"},
           "rotor_defaults": {"kt_n_per_rad2_s2": 5e-6, "kq_nm_per_rad2_s2": 1e-7},
           "rotors": [{"x_m": 0.0, "y_m": 0.2, "spin": 1}, {"x_m": 0.0, "y_m": -0.2, "spin": 1},
                      {"x_m": 0.2, "y_m": 0.0, "spin": -1}, {"x_m": -0.2, "y_m": 0.0, "spin": -1}]}
    with pytest.raises(AirframeError, match="motors.dc"):
        parse_airframe(raw)
    raw["motors"]["dc"] = {"resistance_ohm": 0.1, "inductance_h": 2e-5, "ke_v_s_per_rad": 0.01}
    af = parse_airframe(raw)
    assert af.motor_model == "dc" and af.dc_motor.kt_nm_per_a == 0.01
    raw["motors"]["model"] = "bldc"
    with pytest.raises(AirframeError, match="motors.model"):
        parse_airframe(raw)
    raw["motors"]["model"] = "dc"
    raw["motors"]["dc"]["resistance_ohm"] = -1
    with pytest.raises(AirframeError, match="motors.dc.resistance_ohm"):
        parse_airframe(raw)


def test_external_torque_hook():
    af = load_airframe("luukkonen")
    p = Plant(af, PlantConfig(noise=False, ground=False))
    w_h = af.hover_omega_rad_s()
    p.set_state(rest_state((0.0, 0.0, -50.0), 0.0, (w_h,) * 4))
    p.set_rotor_speed_command((w_h,) * 4)
    torque = (0.01, -0.02, 0.005)
    p.set_external_torque(torque)
    assert p.external_torque_nm == torque
    p.step(40_000)
    x = p.x
    for k, idx in enumerate((P, Q, R)):
        assert x[idx] == pytest.approx(torque[k] / af.inertia_kg_m2[k] * 0.04, rel=0.02)
    p.set_external_torque((0.0, 0.0, 0.0))
    rates = (p.x[P], p.x[Q], p.x[R])
    p.step(4000)
    assert all(math.isclose(a, b, rel_tol=1e-3) for a, b in zip(rates, (p.x[P], p.x[Q], p.x[R])))
    with pytest.raises(ValueError):
        p.set_external_torque((1.0, math.nan, 0.0))
