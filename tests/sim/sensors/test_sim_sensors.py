"""sim.sensors: noise statistics, noise-free exactness, determinism, rates and bits, faults, GPS."""

import dataclasses
import math
import statistics

import pytest

from fcuemu.sim.airframe import GpsNoise, SensorNoise, load_airframe
from fcuemu.sim.dynamics import quat_from_euler, rest_state, world_to_body
from fcuemu.sim.environment import ZURICH_MAG_NED_GAUSS, isa_pressure_pa
from fcuemu.sim.geodesy import LocalFrame, ecef_to_geodetic, geodetic_to_ecef
from fcuemu.sim.plant import Plant, PlantConfig
from fcuemu.sim.rng import NormalStream
from fcuemu.sim.sensors import ACCEL_BITS, BARO_BITS, GYRO_BITS, MAG_BITS
from fcuemu.sim.sensors.common import Schedule, VectorNoise
from fcuemu.sim.sensors.gps import Gps

G = 9.80665


def plant(noise=True, seed=0, **cfg):
    return Plant(load_airframe("luukkonen"), PlantConfig(noise=noise, seed=seed, **cfg))


def test_noise_free_is_exact():
    p = plant(noise=False, initial_yaw_rad=0.6)
    q = p.x[6:10]
    s = p.sample_sensors()
    assert s.fields_updated == ACCEL_BITS | GYRO_BITS | MAG_BITS | BARO_BITS
    assert s.accel_frd_m_s2 == pytest.approx((0.0, 0.0, -G), abs=1e-12)
    assert s.gyro_frd_rad_s == (0.0, 0.0, 0.0)
    assert s.mag_frd_gauss == world_to_body(*q, *ZURICH_MAG_NED_GAUSS)
    assert s.abs_pressure_hpa == isa_pressure_pa(488.0) / 100.0
    assert s.pressure_alt_m == pytest.approx(488.0, abs=1e-9)
    g = p.sample_gps()
    assert g.fix_type == 3 and g.vel_ned_m_s == (0.0, 0.0, 0.0)
    assert (g.lat_deg, g.lon_deg, g.alt_amsl_m) == pytest.approx((47.397742, 8.545594, 488.0), abs=1e-9)
    # flying, tilted and turning: gyro = rates, baro altitude follows
    x = rest_state((3.0, -4.0, -25.0))
    x[6:10] = quat_from_euler(0.2, -0.3, 1.0)
    x[10:13] = [0.1, -0.2, 0.3]
    p.set_state(x)
    s = p.sample_sensors()
    assert s.gyro_frd_rad_s == (0.1, -0.2, 0.3)
    p.step(20_000)  # falling now; the next baro and mag samples are due
    s = p.sample_sensors()
    assert s.fields_updated & (MAG_BITS | BARO_BITS) == MAG_BITS | BARO_BITS
    assert s.pressure_alt_m == pytest.approx(488.0 - p.x[2], abs=1e-6)
    assert s.mag_frd_gauss == pytest.approx(world_to_body(*p.x[6:10], *ZURICH_MAG_NED_GAUSS), abs=1e-15)


def stats(xs):
    return statistics.fmean(xs), statistics.pstdev(xs)


@pytest.mark.parametrize("std, bias_std", [(0.05, 0.02), (0.005, 0.0), (1.5, 10.0)])
def test_vector_noise_statistics(std, bias_std):
    n = 20000
    vn = VectorNoise(SensorNoise(250.0, std, bias_std, 0.0), NormalStream(11, "accel"), True)
    samples = [vn.apply3(k * 4000, 1.0, -2.0, 3.0) for k in range(n)]
    for axis, truth in enumerate((1.0, -2.0, 3.0)):
        mean, sd = stats([s[axis] for s in samples])
        assert mean - truth == pytest.approx(vn.bias[axis], abs=5 * std / math.sqrt(n))
        assert sd == pytest.approx(std, rel=0.04)
    if bias_std == 0.0:
        assert vn.bias == [0.0, 0.0, 0.0]


def test_bias_is_drawn_with_its_std_across_seeds():
    af = load_airframe("luukkonen")
    biases = [Plant(af, PlantConfig(seed=s))._imu.gyro.bias[0] for s in range(400)]
    mean, sd = stats(biases)
    cfg = af.sensors.gyro
    assert abs(mean) < 4 * cfg.bias_std / math.sqrt(400)
    assert sd == pytest.approx(cfg.bias_std, rel=0.2)


def test_random_walk_increments():
    rw, dt_us = 0.01, 4000
    vn = VectorNoise(SensorNoise(250.0, 0.0, 0.0, rw), NormalStream(5, "gyro"), True)
    b = []
    for k in range(20000):
        vn.apply3(k * dt_us, 0.0, 0.0, 0.0)
        b.append(vn.bias[1])
    inc = [u - v for u, v in zip(b[1:], b)]
    mean, sd = stats(inc)
    assert sd == pytest.approx(rw * math.sqrt(dt_us * 1e-6), rel=0.04)


def test_plant_imu_statistics_on_the_ground():
    af = load_airframe("seed003")
    sensors = dataclasses.replace(af.sensors, accel=dataclasses.replace(af.sensors.accel, random_walk=0.0),
                                  gyro=dataclasses.replace(af.sensors.gyro, random_walk=0.0))
    p = Plant(dataclasses.replace(af, sensors=sensors), PlantConfig(seed=4))
    n = 5000
    acc, gyr = [], []
    for _ in range(n):
        s = p.sample_sensors()
        acc.append(s.accel_frd_m_s2)
        gyr.append(s.gyro_frd_rad_s)
        p.step(4000)
    for axis, truth in enumerate((0.0, 0.0, -G)):
        mean, sd = stats([a[axis] for a in acc])
        assert mean - truth == pytest.approx(p._imu.accel.bias[axis], abs=5 * 0.05 / math.sqrt(n))
        assert sd == pytest.approx(sensors.accel.noise_std, rel=0.06)
        mean, sd = stats([g[axis] for g in gyr])
        assert mean == pytest.approx(p._imu.gyro.bias[axis], abs=5 * 0.005 / math.sqrt(n))
        assert sd == pytest.approx(sensors.gyro.noise_std, rel=0.06)


def sample_run(seed, seconds=1.0, **cfg):
    p = plant(seed=seed, **cfg)
    out = []
    for _ in range(int(seconds * 250)):
        out.append((p.sample_sensors(), p.sample_gps()))
        p.step(4000)
    return out


def test_same_seed_identical_different_seed_different():
    a, b, c = sample_run(1), sample_run(1), sample_run(2)
    assert a == b
    assert all(x[0].accel_frd_m_s2 != y[0].accel_frd_m_s2 for x, y in zip(a, c))
    ga = [g for _, g in a if g]
    gc = [g for _, g in c if g]
    assert ga[0].lat_deg != gc[0].lat_deg


def test_rates_and_bits():
    run = sample_run(0, seconds=2.0)
    bits = [s.fields_updated for s, _ in run]
    assert all(b & (ACCEL_BITS | GYRO_BITS) == ACCEL_BITS | GYRO_BITS for b in bits)
    n_mag = sum(1 for b in bits if b & MAG_BITS == MAG_BITS)
    n_baro = sum(1 for b in bits if b & BARO_BITS == BARO_BITS)
    assert n_mag == 200 and n_baro == 100
    assert all(b & ~(ACCEL_BITS | GYRO_BITS | MAG_BITS | BARO_BITS) == 0 for b in bits)
    gps = [g for _, g in run if g is not None]
    assert len(gps) == 20
    # held values between samples
    for (s0, _), (s1, _) in zip(run, run[1:]):
        if not s1.fields_updated & MAG_BITS:
            assert s1.mag_frd_gauss == s0.mag_frd_gauss
        if not s1.fields_updated & BARO_BITS:
            assert s1.abs_pressure_hpa == s0.abs_pressure_hpa


def test_schedule_grid():
    s = Schedule(100.0)
    due = [t for t in range(0, 100_000, 4000) if s.due(t)]
    assert len(due) == 10 and due[0] == 0
    s = Schedule(10.0)
    assert s.due(0) and not s.due(50_000) and s.due(100_000) and s.due(1_000_000) and not s.due(1_050_000)


def test_lost_sensors():
    p = plant()
    p.set_fault("mag_lost", True)
    p.set_fault("baro_lost", True)
    p.set_fault("gps_lost", True)
    held = p.sample_sensors()
    for _ in range(100):
        p.step(4000)
        s = p.sample_sensors()
        assert s.fields_updated == ACCEL_BITS | GYRO_BITS
        assert s.mag_frd_gauss == held.mag_frd_gauss and s.abs_pressure_hpa == held.abs_pressure_hpa
        assert p.sample_gps() is None
    p.set_fault("gps_lost", False)
    p.set_fault("mag_lost", False)
    got = []
    bits = 0
    for _ in range(30):
        p.step(4000)
        bits |= p.sample_sensors().fields_updated
        got.append(p.sample_gps())
    assert bits & MAG_BITS and not bits & BARO_BITS
    assert any(g is not None for g in got)


def test_gps_fix_delay():
    p = plant(gps_fix_delay_s=1.0)
    fixes = []
    for _ in range(500):
        g = p.sample_gps()
        if g:
            fixes.append(g)
        p.step(4000)
    assert [g.fix_type for g in fixes[:10]] == [1] * 10 and all(g.fix_type == 3 for g in fixes[10:])
    sats = [g.satellites for g in fixes[:10]]
    assert sats == sorted(sats) and sats[0] == 0 and fixes[10].satellites == 12
    assert fixes[0].eph_m > 50 and fixes[10].eph_m == pytest.approx(0.6)


def test_gps_noise_statistics():
    cfg = GpsNoise(noise_std_h_m=0.5, noise_std_v_m=0.8, noise_std_vel_m_s=0.1, bias_std_h_m=0.0, bias_std_v_m=0.0)
    frame = LocalFrame(47.397742, 8.545594, 488.0)
    gps = Gps(cfg, frame, seed=9, noise=True)
    ned, vel = [], []
    for k in range(3000):
        g = gps.sample(k * 100_000, (10.0, 20.0, -5.0), (0.0, 0.0, 0.0))
        n, e, d = frame.geodetic_to_ned(g.lat_deg, g.lon_deg, g.alt_amsl_m)
        ned.append((n - 10.0, e - 20.0, d + 5.0))
        vel.append(g.vel_ned_m_s)
    for axis, std in enumerate((0.5, 0.5, 0.8)):
        mean, sd = stats([v[axis] for v in ned])
        assert abs(mean) < 5 * std / math.sqrt(len(ned)) and sd == pytest.approx(std, rel=0.1)
    assert stats([v[0] for v in vel])[1] == pytest.approx(0.1, rel=0.1)


def test_gps_round_trip_below_a_millimetre():
    for lat, lon, alt in [(47.397742, 8.545594, 488.0), (-33.9, 151.2, 5.0), (78.2, 15.6, 100.0), (0.0, -179.9, 0.0)]:
        f = LocalFrame(lat, lon, alt)
        for ned in [(0.0, 0.0, 0.0), (1234.5, -987.6, -150.0), (-25000.0, 40000.0, 800.0), (0.001, 0.002, -0.003)]:
            back = f.geodetic_to_ned(*f.ned_to_geodetic(*ned))
            assert max(abs(a - b) for a, b in zip(ned, back)) < 1e-3 * 1e-3  # well below 1 mm
    x, y, z = geodetic_to_ecef(47.397742, 8.545594, 488.0)
    assert ecef_to_geodetic(x, y, z) == pytest.approx((47.397742, 8.545594, 488.0), abs=1e-9)
    # a degree of latitude is ~111.2 km at 47 deg (WGS84), a degree of longitude ~75.4 km
    f = LocalFrame(47.0, 8.0, 0.0)
    assert f.geodetic_to_ned(48.0, 8.0, 0.0)[0] == pytest.approx(111_200, rel=2e-3)
    assert f.geodetic_to_ned(47.0, 9.0, 0.0)[1] == pytest.approx(75_900, rel=3e-3)


def test_gps_reading_matches_truth_without_noise():
    p = plant(noise=False, ground=False, initial_pos_ned_m=(120.0, -80.0, -30.0))
    x = p.x
    x[3:6] = [3.0, 4.0, -1.0]
    p.set_state(x)
    g = p.sample_gps()
    t = p.truth()
    assert (g.lat_deg, g.lon_deg, g.alt_amsl_m) == (t.lat_deg, t.lon_deg, t.alt_amsl_m)
    assert p.frame.geodetic_to_ned(g.lat_deg, g.lon_deg, g.alt_amsl_m) == pytest.approx((120.0, -80.0, -30.0), abs=1e-6)
    assert g.vel_ned_m_s == (3.0, 4.0, -1.0)
    assert g.cog_deg == pytest.approx(math.degrees(math.atan2(4.0, 3.0)))
