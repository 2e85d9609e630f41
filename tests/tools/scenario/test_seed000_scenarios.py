"""Seed 000's built-in scenarios say what they claim: the attitude scenario tells backstepping from PID,
and Table III flies only with the ideal motors the seed assumes."""

from fcuemu.tools.scenario.assertions import evaluate_all
from fcuemu.tools.scenario.drivers import MilDriver
from fcuemu.tools.scenario.format import load
from fcuemu.tools.scenario.runner import ScenarioRunner


def _fly(name, **over):
    sc = load(name, **over)
    return {r.name.split(" (")[0].split(" ...")[0]: r for r in evaluate_all(sc, ScenarioRunner(sc, MilDriver(sc)).run())}


def test_seed000_attitude_tells_pid_from_backstepping():
    pid = _fly("seed000-attitude", controller="pid", preset="")
    roll = next(r for n, r in pid.items() if n.startswith("roll step"))
    pitch_early = next(r for n, r in pid.items() if n.startswith("... and is below"))
    assert not roll.passed and roll.values["settle_s"] > 0.4           # the cascade settles in ~0.6 s
    assert not pitch_early.passed                                      # and is fast in pitch too


def test_seed000_table3_needs_ideal_motors():
    lag = _fly("seed000-attitude", motor_model="lag")
    floor = next(r for n, r in lag.items() if n.startswith("never below"))
    assert not floor.passed and floor.values["min"] < 1.0              # the roll limit cycle brings it down
