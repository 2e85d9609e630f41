"""Obstacles and the range sensor in scenarios: checked keys, collisions in MIL and PIL, the sensor on the bus."""

import math
import subprocess
import sys

import numpy as np
import pytest

from fcuemu.tools.scenario.assertions import signals
from fcuemu.tools.scenario.drivers import MilDriver
from fcuemu.tools.scenario.format import ScenarioError, parse
from fcuemu.tools.scenario.runner import ScenarioRunner
from fcuemu.tools.vehicle_spec import VehicleSpec, sim_argv

BASE = {"name": "t", "duration_s": 1.0}
PILLAR = {"type": "cylinder", "center_ne_m": [6.0, 0.0], "radius_m": 0.5, "height_m": 10.0}

CRASH = """
name = "crash"
description = "Fly north into a pillar: a collision"
duration_s = 16.0
noise = false
[[obstacles]]
type = "cylinder"
center_ne_m = [6.0, 0.0]
radius_m = 0.5
height_m = 10.0
[[obstacles]]
type = "box"
center_ne_m = [0.0, -8.0]
size_m = [2.0, 1.0, 4.0]
yaw_deg = 45.0
[range_sensor]
rate_hz = 10.0
sectors = 72
max_range_m = 15.0
[[events]]
t = 1.0
action = "arm"
[[events]]
t = 1.0
action = "takeoff"
alt_m = 2.0
[[events]]
t = 8.0
action = "offboard"
pos_ned_m = [12.0, 0.0, -2.0]
[[assert]]
name = "hits the pillar"
signal = "collision"
max = 1.0
min = 0.0
[[assert]]
name = "clear of it before"
signal = "clearance_m"
before_s = 8.0
min = 3.0
"""


@pytest.mark.parametrize("raw, field", [
    ({"obstacles": [{**PILLAR, "radius": 1}]}, r"obstacles\[0\]\.radius: unknown key"),
    ({"obstacles": [{**PILLAR, "type": "sphere"}]}, r"obstacles\[0\]\.type: unknown type 'sphere'"),
    ({"obstacles": [{**PILLAR, "height_m": "tall"}]}, r"obstacles\[0\]\.height_m: must be a number"),
    ({"obstacles": [{"type": "box", "center_ne_m": [0, 0], "size_m": [1, 1, 0]}]}, r"obstacles\[0\]\.size_m\[2\]"),
    ({"obstacles": [{"type": "box", "center_ne_m": [0, 0]}]}, r"obstacles\[0\]\.size_m: missing"),
    ({"range_sensor": {"fov_deg": 400}}, r"range_sensor\.fov_deg: must be a number in \(0, 360\]"),
    ({"range_sensor": {"rate": 10}}, r"range_sensor\.rate: unknown key"),
    ({"range_sensor": {"min_range_m": 5, "max_range_m": 4}}, r"range_sensor\.min_range_m: must be below max_range_m"),
])
def test_bad_world_keys_name_the_field(raw, field):
    with pytest.raises(ScenarioError, match=field):
        parse({**BASE, **raw})


def test_the_world_reaches_mil_and_the_sim_alike():
    sc = parse({**BASE, "obstacles": [PILLAR], "range_sensor": {"sectors": 36}})
    assert MilDriver(sc).v.plant.config.world == sc.world()
    spec = VehicleSpec()
    spec.world = sc.world_doc()
    (arg,) = [a for a in sim_argv(spec, None) if a.startswith("--world=")]
    from fcuemu.sim.world import load_world

    assert load_world(arg.removeprefix("--world=")) == sc.world()
    assert parse(BASE).world() is None and not any(a.startswith("--world") for a in sim_argv(VehicleSpec(), None))


@pytest.fixture(scope="module")
def crash_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("crash") / "crash.toml"
    p.write_text(CRASH)
    return str(p)


def _mil(path):
    from fcuemu.tools.scenario.format import load

    sc = load(path)
    d = MilDriver(sc)
    log = ScenarioRunner(sc, d).run()
    return d, log


def test_a_flight_into_a_pillar_collides_once_deterministically(crash_file):
    d, log = _mil(crash_file)
    sig = signals(log)
    hit = np.flatnonzero(sig["collision"] > 0.5)
    assert hit.size and sig["t"][hit[0]] > 8.0
    assert sig["clearance_m"][hit[0]] < 0.0 <= sig["clearance_m"][hit[0] - 1]
    assert sig["x"][hit[0]] == pytest.approx(6.0 - 0.5 - 0.225, abs=0.05)
    texts = [t for _, _, t in log.texts if t.startswith("Collision:")]
    starts = int(np.sum(np.diff(sig["collision"]) > 0.5))  # each contact that began: one report
    assert len(texts) == starts >= 1 and texts[0].startswith("Collision: obstacle 0 (cylinder) at ")
    # a plastic contact: the vehicle never goes more than one physics step's travel into the pillar
    assert np.min(sig["clearance_m"]) > -0.05
    assert np.max(np.hypot(sig["x"] - 6.0, sig["y"])) > 0.0 and np.min(np.hypot(sig["x"] - 6.0, sig["y"])) > 0.7
    od = d.v.fw.bus.obstacle_distance  # the range sensor, as the firmware has it (OBSTACLE_DISTANCE)
    assert od.valid and len(od.distances_cm) == 72 and od.increment_deg == 5.0 and od.max_distance_cm == 1500
    _, again = _mil(crash_file)
    for c in ("x", "y", "collision", "clearance_m"):
        assert np.array_equal(log.sim[c], again.sim[c])


def test_the_same_flight_in_pil_matches_mil_and_reports_the_collision(crash_file, tmp_path):
    r = subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "pil", "--scenario", crash_file, "--report", str(tmp_path / "rep")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr[-3000:]
    from fcuemu.tools.scenario.drivers import PilDriver
    from fcuemu.tools.scenario.format import load

    sc = load(crash_file)
    pil = ScenarioRunner(sc, PilDriver(sc)).run()
    _, mil = _mil(crash_file)
    for c in ("x", "y", "collision", "clearance_m"):  # the sim's step log: the same columns, bit for bit
        assert np.array_equal(pil.sim[c], mil.sim[c]), c
    texts = [t for _, _, t in pil.texts if t.startswith("Collision:")]  # the sim's STATUSTEXT, relayed by the fcu
    assert texts == [t for _, _, t in mil.texts if t.startswith("Collision:")]


def test_the_sim_checks_its_world_first():
    r = subprocess.run([sys.executable, "-m", "fcuemu.sim", "--world",
                        '{"obstacles": [{"type": "cylinder", "center_ne_m": [1, 2], "radius_m": 0, "height_m": 1}]}'],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "obstacles[0].radius_m: must be a number in (0, 1000]" in r.stderr
    r = subprocess.run([sys.executable, "-m", "fcuemu.sim", "--world", "/nonexistent.json"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and "cannot read" in r.stderr and "Traceback" not in r.stderr
