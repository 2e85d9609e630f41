"""seed002-avoidance: seed 002's navigation around a pillar and a wall, in MIL and in `fcuemu pil` (bit for bit)."""

import subprocess
import sys

import numpy as np

from fcuemu.tools.scenario.assertions import evaluate, signals
from fcuemu.tools.scenario.drivers import MilDriver
from fcuemu.tools.scenario.format import ScenarioError, load, parse
from fcuemu.tools.scenario.runner import ScenarioRunner


def test_mil_reaches_the_goal_clear_of_both_obstacles():
    sc = load("seed002-avoidance")
    runner = ScenarioRunner(sc, MilDriver(sc))
    log = runner.run()
    sig = signals(log)
    results = [evaluate(a, sig) for a in sc.assertions]
    assert all(r.passed for r in results), [r.message for r in results if not r.passed]
    assert np.min(sig["clearance_m"]) >= 0.5 and not np.any(sig["collision"])
    assert not [t for t in log.texts if t[2].startswith("Collision")]
    first_t, first_found, first_path = runner.detections[0]
    assert first_t == 12.0 and len(first_found) == 1  # the wall is hidden behind the pillar at first
    assert len(runner.detections[-1][1]) == 2 and len(first_path) == 3  # found once past the pillar


def test_avoid_needs_an_offboard_hover_first():
    sc = parse({"name": "t", "duration_s": 2.0, "events": [{"t": 1.0, "action": "avoid", "goal_ned_m": [5, 0, -3]}]})
    try:
        ScenarioRunner(sc, MilDriver(sc)).run()
    except ScenarioError as e:
        assert "needs an offboard hover first" in str(e)
    else:
        raise AssertionError("no error")


def test_pil_flies_it_bit_for_bit_as_mil(tmp_path):
    r = subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "pil", "--scenario", "seed002-avoidance",
                        "--report", str(tmp_path / "rep")], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr[-3000:]
    assert "position   pass  max |PIL - MIL| = 0" in r.stdout and "PASS  no collision" in r.stdout
