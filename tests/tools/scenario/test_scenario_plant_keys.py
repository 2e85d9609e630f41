"""Scenario keys for the plant: motor_model, the state at t = 0 (validated, in the sim from the first step)."""

import math

import pytest

from fcuemu.tools.scenario.drivers import MilDriver
from fcuemu.tools.scenario.format import ScenarioError, parse
from fcuemu.tools.vehicle_spec import VehicleSpec, sim_argv

BASE = {"name": "t", "duration_s": 1.0}


def test_motor_model_and_initial_state_parse():
    sc = parse({**BASE, "motor_model": "ideal", "initial_pos_ned_m": [1, 2, -10], "initial_vel_ned_m_s": [0.5, 0, 0],
                "initial_attitude_deg": [5, -3, 90], "initial_rates_deg_s": [100, -50, 10]})
    assert sc.motor_model == "ideal"
    init = sc.initial_state()
    assert init["initial_pos_ned_m"] == (1.0, 2.0, -10.0) and init["initial_rotors_hover"]
    assert init["initial_yaw_rad"] == pytest.approx(math.pi / 2)
    assert init["initial_rates_frd_rad_s"][0] == pytest.approx(math.radians(100))
    assert parse(BASE).initial_state() == {} and parse(BASE).motor_model is None


@pytest.mark.parametrize("raw, field", [
    ({"motor_model": "jet"}, "motor_model"),
    ({"initial_pos_ned_m": [0, 0]}, "initial_pos_ned_m"),
    ({"initial_pos_ned_m": [0, 0, 2.0]}, "below the ground"),
    ({"initial_rates_deg_s": [0, "x", 0]}, "initial_rates_deg_s"),
    ({"initial_attitude_deg": [0, 95, 0]}, "initial_attitude_deg"),
    ({"initial_rates_random_deg_s": -1}, "initial_rates_random_deg_s"),
    ({"initial_velocity": [0, 0, 0]}, "initial_velocity: unknown key"),
])
def test_bad_plant_keys_name_the_field(raw, field):
    with pytest.raises(ScenarioError, match=field):
        parse({**BASE, **raw})


def test_random_rates_come_from_the_seed():
    a = parse({**BASE, "seed": 3, "initial_rates_random_deg_s": 300.0})
    b = parse({**BASE, "seed": 3, "initial_rates_random_deg_s": 300.0})
    c = parse({**BASE, "seed": 4, "initial_rates_random_deg_s": 300.0})
    assert a.initial_rates_deg_s == b.initial_rates_deg_s != c.initial_rates_deg_s
    assert all(-300.0 <= r <= 300.0 for r in a.initial_rates_deg_s) and any(abs(r) > 30 for r in a.initial_rates_deg_s)


def test_mil_plant_starts_in_the_state_and_the_sim_gets_the_same_options():
    sc = parse({**BASE, "airframe": "seed001", "motor_model": "ideal", "initial_pos_ned_m": [0, 0, -10],
                "initial_attitude_deg": [10, 0, 30], "initial_rates_deg_s": [200, -100, 50]})
    d = MilDriver(sc)
    x = d.v.plant.x
    assert x[2] == -10.0 and not d.v.plant.on_ground
    assert x[10:13] == pytest.approx([math.radians(200), math.radians(-100), math.radians(50)])
    assert x[13] == pytest.approx(d.v.plant.airframe.hover_omega_rad_s())   # rotors carrying it
    assert not d.v.plant.model.motor_lag
    spec = VehicleSpec(airframe=sc.airframe)
    spec.motor_model, spec.init_pos_ned_m, spec.init_attitude_deg = "ideal", sc.initial_pos_ned_m, sc.initial_attitude_deg
    argv = sim_argv(spec, None)
    assert "--motor-model" in argv and "--init-pos=0.0,0.0,-10.0" in argv and "--init-att=10.0,0.0,30.0" in argv
    assert not any(a.startswith("--init-vel") for a in argv)  # defaults are not passed
