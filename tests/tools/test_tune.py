"""`fcuemu tune`: tuned gains lower the objective, respect the constraints, and fly `sitl --scenario step-z`."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from fcuemu.fcu.params.registry import ParamRegistry, all_definitions
from fcuemu.tools.cli import main
from fcuemu.tools.tune import param_file, tunable

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    d = tmp_path_factory.mktemp("tune")
    out = d / "tuned.json"
    rc = main(["tune", "--axis", "z", "--objective", "itae", "--max-overshoot", "5", "--min-phase-margin", "45",
               "--budget", "10", "--settle", "1", "--record", "6", "--params", str(out), "--report", str(d / "rep")])
    return rc, out, json.loads((d / "rep" / "report.json").read_text()), d


def test_tuning_lowers_the_objective_within_the_constraints(tuned):
    rc, out, rep, _ = tuned
    assert rc == 0
    before, after = rep["before"], rep["after"]
    assert after["objective"] < 0.95 * before["objective"]
    assert after["overshoot_pct"] <= 5.0 and after["phase_margin_deg"] >= 45.0 and after["feasible"]
    assert rep["evaluations"] <= 10
    data = json.loads(out.read_text())
    assert data["format"] == "fcuemu-params-1"
    assert set(data["params"]) == {"MPC_Z_P", "MPC_Z_VEL_P_ACC", "MPC_Z_VEL_I_ACC"}
    reg = ParamRegistry()
    assert reg.load(str(out)) == []        # every value is one the fcu accepts (in range, float32)
    assert data["params"] == after["values"]


def test_tuned_gains_fly_the_step_z_scenario(tuned):
    _, out, _, d = tuned
    params = d / "fly.json"               # the fcu binds (and rewrites) its --params file: fly a copy
    shutil.copy(out, params)
    proc = subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "sitl", "--scenario", "step-z", "--params", str(params),
                           "--speed", "0", "--instance", "auto", "--log-dir", str(d / "logs")],
                          cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.splitlines()
    assert sum(line.strip().startswith("PASS ") for line in lines) == 2 and lines[-1] == "PASS"
    assert json.loads(params.read_text())["params"]["MPC_Z_P"] == json.loads(out.read_text())["params"]["MPC_Z_P"]


def test_tunable_sets_and_param_file():
    assert tunable("roll", "pid") == ("MC_ROLL_P", "MC_ROLLRATE_P", "MC_ROLLRATE_I", "MC_ROLLRATE_D")
    assert tunable("roll", "pd") == ("MC_ROLL_P", "MC_ROLLRATE_P", "MC_ROLLRATE_D")
    assert tunable("pitch", "backstepping") == ("BS_C3", "BS_C4")
    assert tunable("z", "euler-pid") == ("MPC_Z_P", "MPC_Z_VEL_P_ACC", "MPC_Z_VEL_I_ACC")
    f = param_file({"EUL_ROLL_P": 120.0}, "euler-pd")["params"]
    assert f["ATT_CTRL_MODE"] == 1 and f["EUL_ROLL_I"] == 0.0 and f["EUL_ROLL_P"] == 120.0
    defs = all_definitions()
    assert "MPC_Z_VEL_I_ACC" not in f and defs["MPC_Z_VEL_I_ACC"].min > 0  # the fcu would refuse 0


def test_phase_margin_floor_needs_a_linear_axis(capsys):
    assert main(["tune", "--axis", "x", "--min-phase-margin", "40", "--budget", "2"]) == 2
    assert "min-phase-margin" in capsys.readouterr().err
