"""sim.dynamics + sim.integrator: hover, torque signs per rotor, free fall, gyroscopic coupling,
drag, and RK4 accuracy against scipy's DOP853 on the same f."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fcuemu.sim.airframe import Effects, load_airframe
from fcuemu.sim.dynamics import (P, Q, R, VX, VY, VZ, Model, derivatives, euler_from_quat, quat_from_euler,
                          rest_state, specific_force_frd)
from fcuemu.sim.plant import Plant, PlantConfig

STOCK = ["luukkonen", "seed000", "seed001", "seed003"]
G = 9.80665

# Expected signs of (roll, pitch, yaw) angular acceleration when one rotor speeds up, from PX4's
# layout alone: a rotor on the right (y > 0) rolls left (-), in front (x > 0) pitches up (+),
# counter-clockwise from above yaws right (+, clockwise reaction seen from above).
EXPECTED_SIGNS = {
    "x": {1: (-1, 1, 1), 2: (1, -1, 1), 3: (1, 1, -1), 4: (-1, -1, -1)},
    "+": {1: (-1, 0, 1), 2: (1, 0, 1), 3: (0, 1, -1), 4: (0, -1, -1)},
}


def with_effects(af, **kw):
    return dataclasses.replace(af, effects=dataclasses.replace(af.effects, **kw))


def airborne(af, cfg=None, w=None, state=None):
    """A plant in the air at 50 m, at rest, rotors at w (default hover); state: {index: value}."""
    p = Plant(af, cfg or PlantConfig(ground=False, noise=False))
    wh = af.hover_omega_rad_s() if w is None else w
    x = rest_state((0.0, 0.0, -50.0), 0.0, (wh,) * 4)
    for k, v in (state or {}).items():
        x[k] = v
    p.set_state(x)
    p.set_rotor_speed_command((wh,) * 4)
    return p


@pytest.mark.parametrize("name", STOCK)
def test_hover_stays_put(name):
    af = load_airframe(name)
    p = airborne(af)
    p.step(10_000_000)
    x = p.x
    assert max(abs(v) for v in x[0:2]) < 1e-9 and abs(x[2] + 50.0) < 1e-9
    assert max(abs(v) for v in x[VX:VZ + 1] + x[7:10] + x[P:R + 1]) < 1e-9
    assert abs(x[6] - 1.0) < 1e-12
    # via normalised controls too: u = w_hover / w_max
    p2 = airborne(af)
    p2.set_actuators([af.hover_omega_rad_s() / af.omega_max_rad_s] * 4, True)
    p2.step(2_000_000)
    assert abs(p2.x[2] + 50.0) < 1e-9


@pytest.mark.parametrize("name", STOCK)
@pytest.mark.parametrize("motor", [1, 2, 3, 4])
def test_single_rotor_torque_sign_and_size(name, motor):
    af = load_airframe(name)
    model = Model(af)
    wh = af.hover_omega_rad_s()
    w = [wh] * 4
    w[motor - 1] = wh * 1.1
    x = rest_state((0, 0, -50), 0.0, w)
    d = derivatives(x, w, model)
    rot = af.rotors[motor - 1]
    dT = rot.kt_n_per_rad2_s2 * ((1.1 * wh) ** 2 - wh ** 2)
    dQ = rot.kq_nm_per_rad2_s2 * ((1.1 * wh) ** 2 - wh ** 2)
    ixx, iyy, izz = af.inertia_kg_m2
    expect = (-rot.y_m * dT / ixx, rot.x_m * dT / iyy, rot.spin * dQ / izz)
    for got, exp, sign in zip(d[P:R + 1], expect, EXPECTED_SIGNS[af.frame][motor]):
        assert got == pytest.approx(exp, rel=1e-12, abs=1e-12)
        if sign == 0:
            assert abs(got) < 1e-12
        else:
            assert got * sign > 0.1, (name, motor, d[P:R + 1])
    assert d[VZ] == pytest.approx(-dT / af.mass_kg, rel=1e-9)  # more thrust: accelerates up (-z)


def allocation(af):
    """4x4 matrix: (thrust, tau_x, tau_y, tau_z) = A w^2, from r x F and the spin convention."""
    return np.array([[r.kt_n_per_rad2_s2 for r in af.rotors],
                     [-r.y_m * r.kt_n_per_rad2_s2 for r in af.rotors],
                     [r.x_m * r.kt_n_per_rad2_s2 for r in af.rotors],
                     [r.spin * r.kq_nm_per_rad2_s2 for r in af.rotors]])


@pytest.mark.parametrize("name", STOCK)
@pytest.mark.parametrize("axis", [0, 1, 2])
def test_pure_axis_torque(name, axis):
    af = load_airframe(name)
    model = Model(af)
    weight = af.mass_kg * G
    tau = [0.0, 0.0, 0.0]
    tau[axis] = 0.02 if axis < 2 else 0.005
    w2 = np.linalg.solve(allocation(af), [weight, *tau])
    assert (w2 > 0).all()
    w = [float(math.sqrt(v)) for v in w2]
    d = derivatives(rest_state((0, 0, -50), 0.0, w), w, model)
    inertia = af.inertia_kg_m2
    for k in range(3):
        assert d[P + k] == pytest.approx(tau[k] / inertia[k], abs=1e-9)
    assert abs(d[VZ]) < 1e-9 and abs(d[VX]) < 1e-12 and abs(d[VY]) < 1e-12


@pytest.mark.parametrize("name", ["seed001", "seed003"])
def test_free_fall(name):
    af = with_effects(load_airframe(name), drag=False)
    p = airborne(af, w=0.0)
    p.step(2_000_000)
    x = p.x
    assert x[2] == pytest.approx(-50.0 + 0.5 * G * 4.0, abs=1e-9)
    assert x[VZ] == pytest.approx(2.0 * G, abs=1e-9)
    assert max(abs(v) for v in p.truth().accel_frd_m_s2) < 1e-12  # weightless
    # with linear drag: v(t) = (m g / A)(1 - exp(-A t / m))
    af = load_airframe(name)
    p = airborne(af, w=0.0)
    p.step(3_000_000)
    a, m = af.drag_linear_kg_s[2], af.mass_kg
    vt = m * G / a
    assert p.x[VZ] == pytest.approx(vt * (1 - math.exp(-a * 3.0 / m)), abs=1e-9)
    assert p.x[2] == pytest.approx(-50.0 + vt * (3.0 - m / a * (1 - math.exp(-a * 3.0 / m))), abs=1e-9)
    assert p.truth().accel_frd_m_s2[2] == pytest.approx(-a * p.x[VZ] / m, rel=1e-9)  # drag pushes up


@pytest.mark.parametrize("name", STOCK)
def test_drag_decelerates_and_wind_pushes(name):
    af = load_airframe(name)
    a, m = af.drag_linear_kg_s[0], af.mass_kg
    p = airborne(af, state={VX: 5.0})
    p.step(2_000_000)
    assert p.x[VX] == pytest.approx(5.0 * math.exp(-a * 2.0 / m), rel=1e-9)
    assert p.x[VX] < 5.0 and abs(p.x[VY]) < 1e-9
    p = airborne(af, PlantConfig(ground=False, noise=False, wind_ned_m_s=(0.0, 3.0, 0.0)))
    p.step(2_000_000)
    assert p.x[VY] == pytest.approx(3.0 * (1 - math.exp(-a * 2.0 / m)), rel=1e-9)


def test_quadratic_and_body_axis_drag():
    base = load_airframe("luukkonen")
    af = dataclasses.replace(with_effects(base, quadratic_drag=True), drag_linear_kg_s=(0.1, 0.3, 0.5),
                             drag_quadratic_kg_m=(0.02, 0.04, 0.06))
    model = Model(af)
    assert not model.isotropic_drag
    wh = af.hover_omega_rad_s()
    x = rest_state((0, 0, -10), math.pi / 2, (wh,) * 4)  # heading east: body x = world east
    x[VY] = 2.0
    d = derivatives(x, (wh,) * 4, model)
    assert d[VY] == pytest.approx(-(0.1 + 0.02 * 2.0) * 2.0 / af.mass_kg, rel=1e-9)
    assert abs(d[VX]) < 1e-12 and abs(d[VZ]) < 1e-9
    x[VY], x[VZ] = 0.0, 1.0  # sinking: body z drag (0.5 + 0.06 |v|)
    d = derivatives(x, (wh,) * 4, model)
    assert d[VZ] == pytest.approx(-(0.5 + 0.06) * 1.0 / af.mass_kg, rel=1e-9)


def test_gyroscopic_sign():
    """Rotor angular momentum up (CCW rotors faster), body rolling right: nose pitches down."""
    on = load_airframe("luukkonen")
    off = with_effects(on, gyroscopic=False)
    wh = on.hover_omega_rad_s()
    w = [wh * 1.05, wh * 1.05, wh, wh]  # PX4 motors 1, 2 CCW
    x = rest_state((0, 0, -10), 0.0, w)
    x[P] = 1.0
    d_on, d_off = derivatives(x, w, Model(on)), derivatives(x, w, Model(off))
    h_z = on.rotor_inertia_kg_m2 * sum(-r.spin * wi for r, wi in zip(on.rotors, w))
    assert h_z < 0  # up, in FRD
    extra = d_on[Q] - d_off[Q]
    assert extra == pytest.approx(1.0 * h_z / on.inertia_kg_m2[1], rel=1e-12)
    assert extra < 0
    assert d_on[P] == pytest.approx(d_off[P]) and d_on[R] == pytest.approx(d_off[R])


def world_angular_momentum(af, x):
    qw, qx, qy, qz = x[6:10]
    i = af.inertia_kg_m2
    h_z = af.rotor_inertia_kg_m2 * sum(-r.spin * w for r, w in zip(af.rotors, x[13:17]))
    lb = (i[0] * x[P], i[1] * x[Q], i[2] * x[R] + h_z)
    from fcuemu.sim.dynamics import body_to_world
    return body_to_world(qw, qx, qy, qz, *lb)


def test_gyroscopic_conserves_angular_momentum():
    base = load_airframe("seed000")  # X frame, gyroscopic on
    rotors = tuple(dataclasses.replace(r, kq_nm_per_rad2_s2=0.0) for r in base.rotors)
    af = dataclasses.replace(with_effects(base, drag=False), rotors=rotors)
    wh = af.hover_omega_rad_s()
    w = (wh * 1.2, wh * 1.2, wh * 0.8, wh * 0.8)  # CCW pair fast, CW pair slow: no thrust torque
    p = Plant(af, PlantConfig(ground=False, noise=False))
    x = rest_state((0, 0, -100), 0.3, w)
    x[P], x[Q], x[R] = 2.0, -1.0, 3.0
    p.set_state(x)
    p.set_rotor_speed_command(w)
    l0 = world_angular_momentum(af, p.x)
    p.step(2_000_000)
    l1 = world_angular_momentum(af, p.x)
    assert max(abs(a - b) for a, b in zip(l0, l1)) < 1e-9 * max(abs(v) for v in l0)
    # and the coupling matters: without it the body alone would not keep this momentum
    p_off = Plant(with_effects(af, gyroscopic=False), PlantConfig(ground=False, noise=False))
    p_off.set_state(x)
    p_off.set_rotor_speed_command(w)
    p_off.step(2_000_000)
    l_off = world_angular_momentum(af, p_off.x)
    assert max(abs(a - b) for a, b in zip(l0, l_off)) > 1e-4


def test_specific_force_in_flight():
    af = load_airframe("seed003")
    model = Model(af)
    wh = af.hover_omega_rad_s()
    x = rest_state((0, 0, -10), 0.0, (wh,) * 4)
    x[6:10] = quat_from_euler(0.3, -0.2, 1.0)
    fx, fy, fz = specific_force_frd(x, model)
    assert abs(fx) < 1e-12 and abs(fy) < 1e-12 and fz == pytest.approx(-G, rel=1e-12)  # thrust = weight


def test_quaternion_euler_round_trip():
    for r, p, y in [(0.1, -0.2, 2.5), (-1.0, 0.7, -3.0), (0.0, 0.0, 0.0)]:
        assert euler_from_quat(*quat_from_euler(r, p, y)) == pytest.approx((r, p, y), abs=1e-12)


def manoeuvre_commands(af, seg_s, n, amp=0.05):
    """Open-loop roll/pitch/yaw doublets plus a climb: the vehicle tumbles at up to ~10 rad/s."""
    wh = af.hover_omega_rad_s()
    mix = ([(-1, 1, 1), (1, -1, 1), (1, 1, -1), (-1, -1, -1)] if af.frame == "x"
           else [(-1, 0, 1), (1, 0, 1), (0, 1, -1), (0, -1, -1)])
    for k in range(n):
        t = k * seg_s
        r = amp * math.sin(2 * math.pi * 0.7 * t)
        p = amp * math.sin(2 * math.pi * 0.5 * t + 1.0)
        y = 0.5 * amp * math.sin(2 * math.pi * 0.3 * t)
        c = 0.05 * math.sin(2 * math.pi * 0.2 * t) + 0.02
        yield [wh * (1 + c + r * m[0] + p * m[1] + y * m[2]) for m in mix]


def all_effects_luukkonen():
    af = with_effects(load_airframe("luukkonen"), quadratic_drag=True)
    return dataclasses.replace(af, drag_linear_kg_s=(0.25, 0.25, 0.4))


@pytest.mark.parametrize("name", STOCK + ["luukkonen-all-effects"])
def test_rk4_matches_dop853(name):
    af = all_effects_luukkonen() if name == "luukkonen-all-effects" else load_airframe(name)
    wind = (2.0, -1.0, 0.3)
    p = Plant(af, PlantConfig(ground=False, noise=False, wind_ned_m_s=wind))
    wh = af.hover_omega_rad_s()
    x0 = rest_state((0, 0, -50), 0.0, (wh,) * 4)
    p.set_state(x0)
    y = np.array(x0)
    seg = 0.1
    max_rate = 0.0
    for c in manoeuvre_commands(af, seg, 50):
        p.set_rotor_speed_command(c)
        p.step(100_000)
        sol = solve_ivp(lambda t, s: derivatives(s, c, p.model, wind), (0.0, seg), y, method="DOP853",
                        rtol=1e-10, atol=1e-12)
        y = sol.y[:, -1]
        max_rate = max(max_rate, max(abs(v) for v in p.x[P:R + 1]))
    assert max_rate > 4.0  # it was aggressive
    err = max(abs(a - b) for a, b in zip(p.x[0:3], y[0:3]))
    assert err <= 1e-6, err
