"""sim.battery: open-circuit curve, sag under load, drain."""

import dataclasses

import pytest

from fcuemu.sim.airframe import BatteryParams, load_airframe
from fcuemu.sim.battery import Battery, open_circuit_voltage, terminal
from fcuemu.sim.dynamics import rest_state
from fcuemu.sim.plant import Plant, PlantConfig


def test_open_circuit_curve():
    b = BatteryParams(cells=3, cell_v_full=4.2, cell_v_empty=3.3)
    assert open_circuit_voltage(b, 1.0) == pytest.approx(12.6)
    assert open_circuit_voltage(b, 0.0) == pytest.approx(9.9)
    vs = [open_circuit_voltage(b, s / 100) for s in range(101)]
    assert all(a < c for a, c in zip(vs, vs[1:]))


def test_terminal_solves_the_circuit():
    b = BatteryParams(r_internal_ohm=0.05, efficiency=0.8, avionics_current_a=0.5)
    v, i = terminal(b, 0.7, 150.0)
    e = open_circuit_voltage(b, 0.7)
    assert v == pytest.approx(e - 0.05 * i, rel=1e-12)
    assert i == pytest.approx(150.0 / 0.8 / v + 0.5, rel=1e-12)
    v2, i2 = terminal(b, 0.7, 1e6)  # beyond the pack's maximum power: held at E'/2
    assert v2 == pytest.approx(0.5 * (e - 0.05 * 0.5)) and i2 > 0


def hovering(name, seconds):
    af = load_airframe(name)
    p = Plant(af, PlantConfig(noise=False, ground=False))
    wh = af.hover_omega_rad_s()
    p.set_state(rest_state((0, 0, -10), 0.0, (wh,) * 4))
    p.set_rotor_speed_command((wh,) * 4)
    readings = []
    for _ in range(seconds):
        p.step(1_000_000)
        readings.append(p.battery_reading())
    return p, readings


@pytest.mark.parametrize("name", ["luukkonen", "seed003"])
def test_sags_under_load_and_drains(name):
    rest = Plant(load_airframe(name), PlantConfig(noise=False))
    rest.step(1_000_000)
    r0 = rest.battery_reading()
    bp = rest.airframe.battery
    assert r0.current_a == pytest.approx(bp.avionics_current_a, rel=1e-9)
    p, rs = hovering(name, 60)
    first, last = rs[0], rs[-1]
    assert first.voltage_v < r0.voltage_v - 0.2  # sag I R under hover load
    assert first.current_a > 5.0
    assert last.voltage_v < first.voltage_v  # open-circuit voltage falls as charge goes
    assert last.remaining < first.remaining < 1.0
    # consumed = integral of the current; remaining = 1 - consumed / capacity
    mean_i = sum(r.current_a for r in rs) / len(rs)
    assert last.consumed_mah == pytest.approx(mean_i * 60 / 3.6, rel=0.01)
    assert last.remaining == pytest.approx(1 - last.consumed_mah / bp.capacity_mah, rel=1e-9)
    # electrical power = shaft power / efficiency + avionics
    m = p.model
    shaft = sum(k * w ** 3 for k, w in zip(m.kq, p.x[13:17]))
    assert last.current_a == pytest.approx(shaft / bp.efficiency / last.voltage_v + bp.avionics_current_a, rel=1e-6)


def test_initial_soc_and_empty_battery():
    af = load_airframe("luukkonen")
    p = Plant(af, PlantConfig(noise=False, initial_soc=0.3))
    r = p.battery_reading()
    assert r.remaining == pytest.approx(0.3) and r.consumed_mah == 0.0
    b = Battery(dataclasses.replace(af.battery, capacity_mah=1.0), initial_soc=0.01)
    for _ in range(100):
        b.step(100.0, 1.0)
    assert b.reading().remaining == 0.0 and b.voltage_v > 0.0
