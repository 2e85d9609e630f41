"""Open-loop study (replay path) and the DC motor study."""

import json

import pytest

from fcuemu.sim.airframe import load_airframe
from fcuemu.tools.analyze.motor import study
from fcuemu.tools.analyze.openloop import run_study, step_pattern


@pytest.mark.parametrize("name", ["roll", "pitch", "yaw", "collective"])
def test_open_loop_replay_follows_the_hover_linearisation(name):
    af = load_airframe("seed001")
    r = run_study(af, name, delta_pct=1.0, duration_s=1.0)
    s = r["summary"]
    # small steps: the replayed nonlinear plant and the linear model agree over the first 0.5 s
    assert s["linear_vs_replay_pct_first_0_5s"] < 1.0
    assert abs(s["at_0.5s"]) > 0  # and the open loop does move away (no controller)
    assert sum(step_pattern(af, name) != 0) in (2, 4)


def test_dc_motor_study_plant_matches_the_ode_and_is_slower_than_the_lag():
    s = study(load_airframe("seed001"))
    for key in ("spin_up", "small"):
        r = s[key]
        assert r["plant_vs_ode_pct"] < 0.5
        assert r["tau_electrical_s"] < 1e-3 < r["tau_mechanical_s"]
        assert r["ode_metrics"]["rise_time_s"] > r["lag_metrics"]["rise_time_s"]
    assert s["static"]["max_dev_pct_of_wmax"] < 5.0


def test_analyze_motor_and_open_loop_cli(tmp_path, capsys):
    from fcuemu.tools.cli import main

    assert main(["analyze", "motor", "--report", str(tmp_path / "m")]) == 0
    assert json.loads((tmp_path / "m" / "report.json").read_text())["spin_up"]["v_max"] > 9.0
    assert (tmp_path / "m" / "motor.png").exists()
    assert main(["analyze", "open-loop", "--motor-model", "dc", "--duration", "0.6", "--report", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "Open-loop responses" in out and "(motor model dc)" in out
    assert main(["analyze", "motor", "--airframe", "luukkonen", "--report", str(tmp_path / "x")]) == 2


def test_step_with_the_dc_motor_model_flies():
    from fcuemu.tools.analyze.experiments import StepConfig, resolve_airframe, run_step
    from fcuemu.tools.analyze.linear import analyse_axis

    r = run_step(StepConfig("roll", "pid", airframe="seed001", motor_model="dc", record_s=2.0, settle_s=1.0))
    assert r.ok and r.metrics["overshoot_pct"] < 15.0 and 0.1 < r.metrics["rise_time_s"] < 0.6
    dc = analyse_axis(resolve_airframe("seed001", "dc"), "roll", "pid")
    lag = analyse_axis(resolve_airframe("seed001"), "roll", "pid")
    assert dc["pm_deg"] < lag["pm_deg"] - 5.0  # the slower DC rotor (32 ms against 20 ms) costs phase
    with pytest.raises(ValueError):
        run_step(StepConfig("roll", "pid", airframe="luukkonen", motor_model="dc"))
