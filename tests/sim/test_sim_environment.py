"""sim.environment: ground contact, gusts, ISA atmosphere."""

import dataclasses
import math

import pytest

from fcuemu.sim.airframe import load_airframe
from fcuemu.sim.dynamics import P, PZ, Q, R, VX, VY, VZ, euler_from_quat, quat_from_euler, rest_state
from fcuemu.sim.environment import Wind, ground_contact, isa_altitude_m, isa_pressure_pa, isa_temperature_c
from fcuemu.sim.plant import Plant, PlantConfig
from fcuemu.sim.rng import NormalStream

G = 9.80665


def ground_plant(name="luukkonen", **cfg):
    return Plant(load_airframe(name), PlantConfig(noise=False, **cfg))


def test_starts_resting_on_the_ground():
    p = ground_plant(initial_yaw_rad=1.0)
    assert p.on_ground and p.x[PZ] == 0.0
    s = p.sample_sensors()
    assert s.accel_frd_m_s2 == pytest.approx((0.0, 0.0, -G), abs=1e-12)  # reaction to gravity
    assert p.truth().accel_frd_m_s2 == pytest.approx((0.0, 0.0, -G), abs=1e-12)
    p.step(1_000_000)  # motors off: stays
    assert p.on_ground and p.x[PZ] == 0.0 and euler_from_quat(*p.x[6:10])[2] == pytest.approx(1.0)


def test_thrust_below_weight_never_sinks():
    p = ground_plant()
    af = p.airframe
    u = 0.9 * af.hover_omega_rad_s() / af.omega_max_rad_s
    p.set_actuators([u, u * 1.05, u, u * 0.95], True)  # some torque too: still pinned
    for _ in range(500):
        p.step(4000)
        assert p.x[PZ] == 0.0 and p.on_ground
        assert p.x[VX:VZ + 1] == [0.0, 0.0, 0.0] and p.x[P:R + 1] == [0.0, 0.0, 0.0]
    assert p.sample_sensors().accel_frd_m_s2[2] == pytest.approx(-G)


def test_lifts_off_when_thrust_exceeds_weight():
    p = ground_plant()
    af = p.airframe
    p.set_actuators([1.1 * af.hover_omega_rad_s() / af.omega_max_rad_s] * 4, True)
    p.step(1_000_000)
    assert not p.on_ground and p.x[PZ] < -0.1 and p.x[VZ] < 0


def test_lands_without_bounce_or_slide():
    af = load_airframe("seed003")
    p = Plant(af, PlantConfig(noise=False, initial_pos_ned_m=(0.0, 0.0, -2.0)))
    assert not p.on_ground
    x = p.x
    x[VX], x[VY], x[VZ] = 2.0, -1.0, 1.5  # coming in fast, sideways, tilted and rotating
    x[6:10] = quat_from_euler(0.2, -0.1, 0.5)
    x[P], x[R] = 0.5, -0.3
    p.set_state(x)
    u = 0.8 * af.hover_omega_rad_s() / af.omega_max_rad_s
    p.set_actuators([u] * 4, True)
    touchdown = None
    for k in range(1500):
        p.step(4000)
        assert p.x[PZ] <= 0.0
        if p.on_ground and touchdown is None:
            touchdown = p.x
        if touchdown is not None:
            assert p.on_ground  # no bounce
            assert p.x[0:3] == touchdown[0:3]  # no slide
    assert touchdown is not None
    roll, pitch, _ = euler_from_quat(*p.x[6:10])
    assert roll == 0.0 and pitch == 0.0
    assert p.x[VX:VZ + 1] == [0.0, 0.0, 0.0] and p.x[P:R + 1] == [0.0, 0.0, 0.0]
    assert p.sample_sensors().accel_frd_m_s2 == pytest.approx((0.0, 0.0, -G), abs=1e-12)


def test_ground_can_be_switched_off():
    af = load_airframe("seed001")
    af = dataclasses.replace(af, effects=dataclasses.replace(af.effects, ground=False))
    p = Plant(af, PlantConfig(noise=False))
    assert not p.on_ground
    p.step(1_000_000)
    assert p.x[PZ] > 4.0  # fell through the plane
    p2 = Plant(load_airframe("seed001"), PlantConfig(noise=False, ground=False))
    p2.step(1_000_000)
    assert p2.x[PZ] > 4.0


def test_ground_contact_is_a_pure_projection():
    x = rest_state((1.0, 2.0, -0.5))
    assert ground_contact(x) == (x, False)
    y = rest_state((1.0, 2.0, 0.3), 0.7, (100.0, 0, 0, 0))
    y[VX] = 3.0
    y[6:10] = quat_from_euler(0.4, 0.2, 0.7)
    z, on = ground_contact(y)
    assert on and z is not y and y[PZ] == 0.3
    assert z[PZ] == 0.0 and z[VX] == 0.0 and z[13] == 100.0
    assert euler_from_quat(*z[6:10]) == pytest.approx((0.0, 0.0, 0.7), abs=1e-12)


def test_gust_statistics():
    w = Wind((1.0, 0.0, 0.0), 1.5, 2.0, NormalStream(3, "wind"))
    dt = 0.1
    xs = [w.step(dt) for _ in range(100_000)]
    n = [v[0] - 1.0 for v in xs]
    mean = sum(n) / len(n)
    std = math.sqrt(sum((v - mean) ** 2 for v in n) / len(n))
    assert abs(mean) < 0.15 and std == pytest.approx(1.5, rel=0.08)
    lag = int(2.0 / dt)  # autocorrelation at one correlation time: exp(-1)
    ac = sum(a * b for a, b in zip(n, n[lag:])) / (len(n) - lag) / std ** 2
    assert ac == pytest.approx(math.exp(-1), abs=0.08)
    w.set((0.0, 0.0, 0.0), 0.0)
    assert w.step(dt) == (0.0, 0.0, 0.0)


def test_set_wind_at_run_time_moves_the_vehicle():
    af = load_airframe("luukkonen")
    p = Plant(af, PlantConfig(noise=False, ground=False, initial_pos_ned_m=(0, 0, -20)))
    wh = af.hover_omega_rad_s()
    p.set_state(rest_state((0, 0, -20), 0.0, (wh,) * 4))
    p.set_rotor_speed_command((wh,) * 4)
    p.step(400_000)
    assert p.x[VX] == 0.0
    p.set_wind((4.0, 0.0, 0.0), 0.5)
    p.step(2_000_000)
    assert p.x[VX] > 1.0 and p.wind_ned_m_s != (4.0, 0.0, 0.0)


def test_isa():
    assert isa_pressure_pa(0.0) == 101325.0
    assert isa_pressure_pa(11000.0) == pytest.approx(22632.1, rel=1e-4)  # ICAO tropopause
    assert isa_temperature_c(0.0) == pytest.approx(15.0)
    for h in (-200.0, 0.0, 488.0, 3000.0):
        assert isa_altitude_m(isa_pressure_pa(h)) == pytest.approx(h, abs=1e-6)
    assert isa_pressure_pa(488.0) - isa_pressure_pa(489.0) == pytest.approx(11.4, rel=0.02)  # ~11.4 Pa/m
