"""The sim's part of a snapshot: a plant restored mid-flight continues bit for bit (physics, motors,
battery, gusts, sensor noise and schedules, faults); another airframe is refused."""

import dataclasses

import pytest

from fcuemu.iolib.snapshot import SnapshotError
from fcuemu.sim import snapshot as sim_snapshot
from fcuemu.sim.airframe import load_airframe
from fcuemu.sim.plant import Plant, PlantConfig

CFG = PlantConfig(seed=7, gust_std_m_s=1.5, wind_ned_m_s=(1.0, -0.5, 0.0))


def _drive(p: Plant, steps: int, out: list) -> None:
    for i in range(steps):
        u = 0.55 + 0.05 * ((p.time_us // 4000) % 7) / 7
        p.set_actuators((u, u * 0.98, u * 1.01, u), True)
        p.step(4000)
        g = p.sample_gps()
        out.append((p.time_us, tuple(p.x), p.sample_sensors(), g, p.battery_reading(), p.wind_ned_m_s))


@pytest.mark.parametrize("airframe", ["luukkonen", "seed001"])
def test_a_restored_plant_continues_exactly(airframe):
    af = load_airframe(airframe)
    a, log_a = Plant(af, CFG), []
    _drive(a, 300, [])
    a.set_fault("motor3_efficiency", 0.8)
    a.set_fault("mag_lost", True)
    part = sim_snapshot.capture(a, 300)
    _drive(a, 400, log_a)
    b = Plant(af, CFG)  # a fresh plant, of the same airframe
    assert sim_snapshot.restore(part, b) == 300
    assert b.faults["motor3_efficiency"] == 0.8 and b.faults["mag_lost"]
    log_b = []
    _drive(b, 400, log_b)
    assert repr(log_a) == repr(log_b)


def test_another_airframe_or_a_changed_one_is_refused():
    af = load_airframe("luukkonen")
    meta = sim_snapshot.meta(Plant(af, CFG))
    sim_snapshot.check(meta, Plant(af, CFG))
    with pytest.raises(SnapshotError, match="taken with airframe 'luukkonen', this vehicle flies 'seed001'"):
        sim_snapshot.check(meta, Plant(load_airframe("seed001"), CFG))
    heavier = dataclasses.replace(af, mass_kg=af.mass_kg * 1.1)
    with pytest.raises(SnapshotError, match="the airframe file changed"):
        sim_snapshot.check(meta, Plant(heavier, CFG))
