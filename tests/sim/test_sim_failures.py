"""The sim's failure models (sim/faults.py): each pair does to the plant's outputs what the part would."""

import pytest

from fcuemu.iolib.wire import FAILURE_TYPES as T
from fcuemu.iolib.wire import FAILURE_UNITS as U
from fcuemu.iolib.wire import SIM_FAILURES
from fcuemu.sim.airframe import load_airframe
from fcuemu.sim.plant import FailureError, Plant, PlantConfig
from fcuemu.sim.sensors.readings import ACCEL_BITS, BARO_BITS, GYRO_BITS, MAG_BITS


def plant(**kw):
    p = Plant(load_airframe("luukkonen"), PlantConfig(seed=4, **kw))
    for _ in range(30):
        p.step(4000)
        p.sample_sensors()
    return p


def samples(p, n=30):
    out = []
    for _ in range(n):
        p.step(4000)
        out.append(p.sample_sensors())
    return out


@pytest.mark.parametrize("unit, bits", [("gyro", GYRO_BITS), ("accel", ACCEL_BITS), ("mag", MAG_BITS),
                                        ("baro", BARO_BITS)])
def test_sensor_off_clears_its_bits_and_ok_restores(unit, bits):
    p = plant()
    p.set_failure(U[unit], 0, T["off"])
    assert all(not s.fields_updated & bits for s in samples(p))
    p.set_failure(U[unit], 1, T["ok"])
    assert any(s.fields_updated & bits == bits for s in samples(p))


@pytest.mark.parametrize("unit, field", [("gyro", "gyro_frd_rad_s"), ("accel", "accel_frd_m_s2"),
                                         ("mag", "mag_frd_gauss"), ("baro", "abs_pressure_hpa")])
def test_stuck_repeats_the_last_value_and_garbage_spreads(unit, field):
    p = plant()
    last = getattr(p.sample_sensors(), field)
    p.set_failure(U[unit], 0, T["stuck"])
    assert {getattr(s, field) for s in samples(p)} == {last}
    p.set_failure(U[unit], 0, T["garbage"])
    vals = [getattr(s, field) for s in samples(p, 60)]
    assert len(set(vals)) > 3 and vals != [last] * 60


def test_gps_off_battery_off_and_cell_failure():
    p = plant()
    p.set_failure(U["gps"], 0, T["off"])
    got = [p.sample_gps() for _ in range(30) if not p.step(4000)]
    assert got == [None] * 30
    v0 = p.battery_reading().voltage_v
    p.set_failure(U["battery"], 1, T["wrong"])
    p.step(4000)
    assert p.battery_reading().voltage_v < 0.75 * v0  # one of three cells gone
    p.set_failure(U["battery"], 0, T["off"])
    assert p.battery_reading() is None
    p.set_failure(U["battery"], 0, T["ok"])
    p.step(4000)
    assert p.battery_reading().voltage_v == pytest.approx(v0, rel=0.02)


def test_motor_off_stuck_weak():
    p = Plant(load_airframe("luukkonen"), PlantConfig(seed=1, ground=False, noise=False))
    p.set_actuators((0.6, 0.6, 0.6, 0.6), True)
    p.step(400_000)
    w = p.x[13:17]
    p.set_failure(U["motor"], 1, T["off"])
    p.set_failure(U["motor"], 2, T["stuck"])
    p.set_actuators((0.9, 0.9, 0.9, 0.9), True)
    p.step(400_000)
    w2 = p.x[13:17]
    assert w2[0] < 0.05 * w[0] and w2[1] == pytest.approx(w[1], rel=1e-3) and w2[2] > 1.1 * w[2]
    p.set_failure(U["motor"], 0, T["ok"])
    p.set_failure(U["motor"], 4, T["wrong"])
    assert p.failures == {"motor4": "wrong"}


def test_refusals_name_the_problem():
    p = plant()
    with pytest.raises(FailureError) as e:
        p.set_failure(U["motor"], 5, T["off"])
    assert not e.value.unsupported and "no instance 5" in str(e.value)
    with pytest.raises(FailureError) as e:
        p.set_failure(U["gyro"], 2, T["off"])
    assert not e.value.unsupported
    with pytest.raises(FailureError) as e:
        p.set_failure(U["airspeed"], 0, T["off"])
    assert e.value.unsupported
    with pytest.raises(FailureError) as e:
        p.set_failure(U["gps"], 0, T["stuck"])
    assert e.value.unsupported and (U["gps"], T["stuck"]) not in SIM_FAILURES


def test_same_seed_same_garbage():
    a, b = plant(), plant()
    for p in (a, b):
        p.set_failure(U["gyro"], 0, T["garbage"])
    assert [s.gyro_frd_rad_s for s in samples(a)] == [s.gyro_frd_rad_s for s in samples(b)]
