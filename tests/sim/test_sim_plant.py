"""sim.plant: the public API the lead codes against."""

import dataclasses
import math

import pytest

from fcuemu.sim.airframe import load_airframe
from fcuemu.sim.dynamics import N_STATE, P, Q, R, W1, rest_state
from fcuemu.sim.plant import FAULTS, Plant, PlantConfig


def test_api_shape():
    p = Plant(load_airframe("luukkonen"), PlantConfig())
    assert p.time_us == 0 and isinstance(p.time_us, int)
    x = p.x
    assert len(x) == N_STATE and all(isinstance(v, float) for v in x)
    x[0] = 99.0
    assert p.x[0] == 0.0  # a copy
    p.step(8000)
    assert p.time_us == 8000
    with pytest.raises(ValueError, match="multiple of physics_dt_us"):
        p.step(3000)
    with pytest.raises(ValueError):
        p.step(0)
    p.advance(1500)
    assert p.time_us == 9500
    t = p.truth()
    assert (t.lat_deg, t.lon_deg, t.alt_amsl_m) == pytest.approx((47.397742, 8.545594, 488.0), abs=1e-9)
    assert t.time_us == 9500 and t.on_ground
    with pytest.raises(ValueError):
        PlantConfig(physics_dt_us=0)


def test_actuator_mapping():
    af = load_airframe("seed000")
    p = Plant(af, PlantConfig())
    wmin, wmax = af.omega_min_rad_s, af.omega_max_rad_s
    p.set_actuators([0.5, 0.0, 1e-4, 2.0], True)
    assert p.w_cmd == pytest.approx((0.5 * wmax, 0.0, wmin, wmax))
    p.set_actuators([float("nan"), -1.0, 0.3, 0.3], True)
    assert p.w_cmd == pytest.approx((0.0, 0.0, 0.3 * wmax, 0.3 * wmax))
    p.set_actuators([0.5] * 4, False)
    assert p.w_cmd == (0.0,) * 4
    p.set_actuators([0.5] * 4 + [0.9] * 12, True)  # HIL_ACTUATOR_CONTROLS has 16: motors first
    assert p.w_cmd == pytest.approx((0.5 * wmax,) * 4)
    with pytest.raises(ValueError):
        p.set_actuators([0.5] * 3, True)
    p.set_rotor_speed_command([-5.0, 100.0, 1e9, 300.0])
    assert p.w_cmd == (0.0, 100.0, wmax, 300.0)


def test_motor_lag_and_no_lag():
    af = load_airframe("luukkonen")
    p = Plant(af, PlantConfig(ground=False, noise=False, physics_dt_us=1000))
    p.set_rotor_speed_command([500.0] * 4)
    p.step(int(af.motor_tau_s * 1e6))
    assert p.x[W1] == pytest.approx(500.0 * (1 - math.exp(-1)), rel=1e-9)
    p.step(1_000_000)
    assert p.x[W1] == pytest.approx(500.0, rel=1e-9)
    assert all(0.0 <= w <= af.omega_max_rad_s for w in p.x[W1:])
    no_lag = dataclasses.replace(af, effects=dataclasses.replace(af.effects, motor_lag=False))
    q = Plant(no_lag, PlantConfig(ground=False, noise=False))
    q.set_rotor_speed_command([400.0, 410.0, 420.0, 430.0])
    q.step(4000)
    assert q.x[W1:] == [400.0, 410.0, 420.0, 430.0]


def hover_plant(name, **cfg):
    af = load_airframe(name)
    p = Plant(af, PlantConfig(ground=False, noise=False, **cfg))
    wh = af.hover_omega_rad_s()
    p.set_state(rest_state((0, 0, -20), 0.0, (wh,) * 4))
    p.set_rotor_speed_command((wh,) * 4)
    return p


def test_motor_efficiency_fault():
    p = hover_plant("seed003")
    assert set(p.faults) == set(FAULTS)
    p.set_fault("motor1_efficiency", 0.7)  # front-right, CCW: loses thrust there
    p.step(200_000)
    assert p.x[P] > 0.01  # rolls right (right side drops)
    assert p.x[Q] < -0.01  # pitches down (front drops)
    assert p.x[R] < 0  # less CCW reaction: yaws left
    assert p.faults["motor1_efficiency"] == 0.7
    with pytest.raises(ValueError, match="unknown fault"):
        p.set_fault("rotor_fell_off", True)
    with pytest.raises(ValueError):
        p.set_fault("motor5_efficiency", 0.5)
    with pytest.raises(ValueError):
        p.set_fault("motor2_efficiency", 1.5)


def run_noisy(seed, steps=300, gust=0.8):
    af = load_airframe("luukkonen")
    p = Plant(af, PlantConfig(seed=seed, gust_std_m_s=gust, wind_ned_m_s=(1.0, 0.0, 0.0)))
    u = 1.05 * af.hover_omega_rad_s() / af.omega_max_rad_s
    out = []
    for k in range(steps):
        p.set_actuators([u, u, u * 1.001, u], True)
        p.step(4000)
        out.append((p.sample_sensors(), p.sample_gps(), p.battery_reading(), tuple(p.x)))
    return out


def test_same_seed_same_run_different_seed_different():
    a, b, c = run_noisy(7), run_noisy(7), run_noisy(8)
    assert a == b
    assert a[-1][3] != c[-1][3]  # gusts differ, so does the flight
    assert [s.accel_frd_m_s2 for s, *_ in a] != [s.accel_frd_m_s2 for s, *_ in c]


def test_physics_dt_divides_control_step():
    """A finer physics step changes the answer only at the integrator's error level."""
    a, b = hover_plant("luukkonen"), hover_plant("luukkonen", physics_dt_us=1000)
    for p in (a, b):
        p.set_rotor_speed_command([700.0, 650.0, 640.0, 660.0])
        p.step(1_000_000)
    assert max(abs(u - v) for u, v in zip(a.x[0:3], b.x[0:3])) < 1e-5


def test_initial_state_in_flight():
    import math

    from fcuemu.sim.airframe import load_airframe, with_motor_model
    from fcuemu.sim.plant import Plant, PlantConfig, initial_state_fields

    af = with_motor_model(load_airframe("seed001"), "ideal")
    p = Plant(af, PlantConfig(noise=False, **initial_state_fields((0, 0, -10), (1, 0, 0), (20, -10, 45), (300, 0, -300))))
    tr = p.truth()
    assert tr.pos_ned_m == (0.0, 0.0, -10.0) and tr.vel_ned_m_s == (1.0, 0.0, 0.0) and not tr.on_ground
    assert tr.rates_frd_rad_s == pytest.approx((math.radians(300), 0.0, math.radians(-300)))
    from fcuemu.tools.scenario.assertions import quat_to_euler

    r, pch, y = quat_to_euler(*tr.q_wxyz)
    assert (math.degrees(r), math.degrees(pch), math.degrees(y)) == pytest.approx((20, -10, 45))
    s = p.sample_sensors()   # the accelerometer reads the thrust of hover rotors along body -z
    assert s.accel_frd_m_s2[2] == pytest.approx(-9.80665, abs=0.3)
    # on the ground: at rest, rotors still
    q = Plant(af, PlantConfig(noise=False, **initial_state_fields((0, 0, 0), (0, 0, 0), (0, 0, 30), (0, 0, 0))))
    assert q.on_ground and q.x[13] == 0.0
