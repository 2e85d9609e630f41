"""`start_from`: a scenario that starts from a snapshot (a failure test that starts in the air), in MIL and
over the processes (`fcuemu pil` compares them), its times counted from the snapshot's; bad input refused."""

import subprocess
import sys

import pytest

from fcuemu.tools.mil import MilVehicle
from fcuemu.tools.scenario.assertions import evaluate_all
from fcuemu.tools.scenario.drivers import MilDriver
from fcuemu.tools.scenario.format import ScenarioError, load
from fcuemu.tools.vehicle import m

GPS_LOSS = """
name = "gps-loss-in-the-air"
start_from = "hover.fcuemu-snapshot"
duration_s = 12.0
wind_ned_m_s = [1.0, 0.0, 0.0]
[params]
COM_POS_FS_DELAY = 1
[[events]]
t = 1.0
action = "fault"
name = "gps_lost"
value = 1.0
[[assert]]
name = "starts in the air"
signal = "alt"
before_s = 0.5
min = 2.0
[[assert]]
name = "comes down without GPS"
signal = "alt"
after_s = 11.5
max = 0.3
"""


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    d = tmp_path_factory.mktemp("start-from")
    v = MilVehicle(seed=6)
    v.run_to(1_000_000)
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0 and v.command(m.MAV_CMD_NAV_TAKEOFF) == 0
    v.run_to(8_000_000)
    v.snapshot(str(d / "hover.fcuemu-snapshot"))
    path = d / "gps-loss.toml"
    path.write_text(GPS_LOSS)
    return str(path)


def test_a_scenario_starts_in_the_air_and_counts_from_the_snapshot(scenario):
    from fcuemu.tools.scenario.runner import ScenarioRunner

    sc = load(scenario)
    run = ScenarioRunner(sc, MilDriver(sc)).run()
    assert run.t0_us == 8_000_000 and run.sim["t_us"][0] == 8_004_000 and run.sim["t_us"][-1] == 20_000_000
    assert [(t, a) for t, a, _ in run.command_results] == [(9.0, "fault")]
    results = evaluate_all(sc, run)
    assert all(r.passed for r in results), [(r.name, r.message) for r in results]


def test_mil_and_pil_of_a_start_from_scenario_agree(scenario):
    r = subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "pil", "--scenario", scenario],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr[-2000:]


@pytest.mark.parametrize("extra, words", [
    ('seed = 3\n', "seed come(s) from the snapshot"),
    ('controller = "pid"\n', "controller come(s) from the snapshot"),
    ('airframe = "seed001"\n', "taken with airframe 'luukkonen', this vehicle flies 'seed001'"),
])
def test_start_from_conflicts_are_one_line(scenario, tmp_path, extra, words):
    import shutil

    shutil.copy(scenario.replace("gps-loss.toml", "hover.fcuemu-snapshot"), tmp_path / "hover.fcuemu-snapshot")
    bad = tmp_path / "bad.toml"
    bad.write_text(extra + GPS_LOSS)
    with pytest.raises(ScenarioError) as e:
        load(str(bad))
    assert words in str(e.value) and "\n" not in str(e.value)


def test_a_missing_or_broken_snapshot_is_refused_before_anything_starts(tmp_path):
    sc = tmp_path / "s.toml"
    sc.write_text(GPS_LOSS)
    r = subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "sitl", "--scenario", str(sc)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "cannot read snapshot" in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "hover.fcuemu-snapshot").write_bytes(b"FCUEMU-SNAPSHOT\n{}")
    with pytest.raises(ScenarioError, match="damaged header"):
        load(str(sc))
