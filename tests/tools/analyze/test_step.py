"""Closed-loop MIL steps: seed 001's finding (PD leaves a steady-state error under a constant disturbance,
PID removes it), and the CLI's report."""

import json
import math

import pytest

from fcuemu.fcu.control.chain import ControlChain
from fcuemu.sim.airframe import load_airframe
from fcuemu.tools.analyze.experiments import INTEGRAL_PARAMS, StepConfig, controller_params, run_step
from fcuemu.tools.analyze.linear_plant import firmware_params

TORQUE = 0.02  # N m about body x: a centre-of-gravity offset of ~4 mm on luukkonen


def test_pd_keeps_a_steady_state_error_that_pid_removes():
    pid = run_step(StepConfig("roll", "pid", torque_frd_nm=(TORQUE, 0.0, 0.0)))
    pd = run_step(StepConfig("roll", "pd", torque_frd_nm=(TORQUE, 0.0, 0.0)))
    assert pid.ok and pd.ok
    e_pid = math.degrees(pid.metrics["steady_state_error"])
    e_pd = math.degrees(pd.metrics["steady_state_error"])
    # the PD's offset is the disturbance over its static loop gain: tau / (K P_rate P_att) in normalised torque
    reg = firmware_params(load_airframe("luukkonen"))
    tpu = ControlChain(reg).mixer.alloc.torque_per_unit[0]
    gain = reg["MC_ROLLRATE_K"] * reg["MC_ROLLRATE_P"] * reg["MC_ROLL_P"]
    expect = -math.degrees(TORQUE / tpu / gain)   # the torque rolls the vehicle past the setpoint
    assert e_pd == pytest.approx(expect, rel=0.1)
    assert abs(e_pd) > 0.8
    assert abs(e_pid) < 0.05 * abs(e_pd)
    # and without the disturbance the PD has no offset: it is the disturbance, not the law
    clean = run_step(StepConfig("roll", "pd"))
    assert abs(math.degrees(clean.metrics["steady_state_error"])) < 0.05


def test_pd_means_every_integral_gain_zeroed():
    p = controller_params("pd")
    assert p["ATT_CTRL_MODE"] == 0 and all(p[n] == 0.0 for n in INTEGRAL_PARAMS)
    assert controller_params("euler-pd")["ATT_CTRL_MODE"] == 1
    assert controller_params("backstepping") == {"ATT_CTRL_MODE": 2}
    with pytest.raises(ValueError):
        controller_params("lqr")


def test_analyze_step_cli_writes_the_report(tmp_path, capsys):
    from fcuemu.tools.cli import main

    rc = main(["analyze", "step", "--axis", "yaw", "--controller", "pid,backstepping", "--record", "2",
               "--settle", "1", "--report", str(tmp_path)])
    assert rc == 0
    out = capsys.readouterr().out
    assert "yaw step of 30 deg" in out and "backstepping" in out
    data = json.loads((tmp_path / "report.json").read_text())
    m = data["axes"]["yaw"]["pid"]
    assert 0.3 < m["rise_time_s"] < 1.5 and m["ok"]
    assert (tmp_path / "step_yaw.png").stat().st_size > 10_000
    assert "| controller |" in (tmp_path / "report.md").read_text()


def test_pd_with_an_integral_gain_set_on_top_is_an_error_not_a_pid(capsys):
    from fcuemu.tools.cli import main

    with pytest.raises(ValueError, match="EUL_ROLL_I"):
        StepConfig("roll", "euler-pd", params={"EUL_ROLL_I": 5.0})
    StepConfig("roll", "euler-pd", params={"EUL_ROLL_I": 0.0, "EUL_ROLL_P": 100.0})  # zero or other gains: fine
    for kind in ("step", "linear"):
        rc = main(["analyze", kind, "--axis", "roll", "--controller", "pid,pd", "--set", "MC_ROLLRATE_I=0.2"])
        assert rc == 2
        err = capsys.readouterr().err
        assert "MC_ROLLRATE_I=0.2 would make it a PID" in err and "Traceback" not in err


def test_a_vehicle_that_hits_the_ground_is_not_ok():
    r = run_step(StepConfig("z", "pid", size=-6.0, settle_s=1.0, record_s=6.0))  # 6 m down from a 5 m hover
    assert not r.ok
    assert "hit the ground" in r.note


def test_seed001_controllers_step_and_their_pd_offset():
    pid = run_step(StepConfig("roll", "seed001-pid", airframe="seed001", record_s=2.0, settle_s=1.0))
    assert pid.ok and controller_params("seed001-pd") == {"ATT_CTRL_MODE": 3, **{n: 0.0 for n in INTEGRAL_PARAMS}}
    assert 0.3 < pid.metrics["rise_time_s"] < 2.0  # Kp 3, Kd 4: roots -1 and -3 (PD), slow by design
