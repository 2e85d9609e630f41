"""`fcuemu pil` end to end: a passing run with its report files, a deliberately failing one, the serial link."""

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

SHORT_YAW = """
name = "short-yaw"
description = "A short yaw step for the PIL tests"
duration_s = 9.0
[[events]]
t = 1.0
action = "arm"
[[events]]
t = 1.0
action = "takeoff"
alt_m = 3.0
[[events]]
t = 5.0
action = "offboard"
pos_ned_m = [0.0, 0.0, -3.0]
yaw_deg = 0.0
[[events]]
t = 6.0
action = "offboard"
pos_ned_m = [0.0, 0.0, -3.0]
yaw_deg = 60.0
[[assert]]
name = "stays up"
signal = "alt"
after_s = 4.0
min = 2.0
"""


def _pil(*args, timeout=240):
    return subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "pil", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture
def scenario_file(tmp_path):
    p = tmp_path / "short-yaw.toml"
    p.write_text(SHORT_YAW)
    return str(p)


def test_pil_passes_and_writes_its_report(scenario_file, tmp_path):
    rep, junit = tmp_path / "rep", tmp_path / "pil.xml"
    r = _pil("--scenario", scenario_file, "--report", str(rep), "--junit", str(junit), "--speeds", "0,2")
    assert r.returncode == 0, r.stdout + r.stderr
    data = json.loads((rep / "report.json").read_text())
    assert data["passed"] and data["comparison"]["passed"] and data["speed_invariance"]["identical"]
    assert set(data["profile"]) >= {"estimator", "attitude", "mixer", "hil_out"}
    assert all(t["runs"] > 0 for t in data["profile"].values())
    assert "MIL against PIL" in (rep / "report.md").read_text()
    for png in ("position_attitude.png", "error.png"):
        assert (rep / png).stat().st_size > 10_000
    suite = ET.parse(junit).getroot()
    assert int(suite.get("failures")) == 0 and int(suite.get("tests")) >= 3


def test_a_different_gain_in_pil_is_caught_and_the_right_signals_are_named(scenario_file, tmp_path):
    rep = tmp_path / "rep"
    r = _pil("--scenario", scenario_file, "--report", str(rep), "--pil-set", "MC_YAWRATE_P=0.4")
    assert r.returncode == 1, r.stdout + r.stderr
    data = json.loads((rep / "report.json").read_text())
    assert not data["passed"] and not data["comparison"]["passed"]
    first = data["comparison"]["first_divergence"]
    # The yaw-rate gain acts first on the yaw torque and the motor commands, in the same step.
    assert "actuators.torque_z" in first, first
    assert "out of tolerance" in r.stdout


def test_pil_over_the_serial_link_passes(scenario_file):
    r = _pil("--scenario", scenario_file, "--link", "serial")
    assert r.returncode == 0, r.stdout + r.stderr


def test_bad_scenario_is_one_clear_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[[events]]\nt = 1\naction = "fly-to-the-moon"\n')
    r = _pil("--scenario", str(bad))
    assert r.returncode == 2 and "unknown action" in r.stderr and "Traceback" not in r.stderr
