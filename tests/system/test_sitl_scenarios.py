"""`fcuemu sitl --scenario`: built-in flights on the real processes, no client; verdict and numbers printed."""

import re
import subprocess
import sys

import pytest


def _sitl(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "sitl", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("scenario", ["seed000-trajectory", "seed000-trajectory-backstepping"])
def test_seed000_trajectory_is_tracked_with_pid_and_backstepping(scenario):
    r = _sitl("--scenario", scenario, "--speed", "0")
    print(r.stdout)
    assert r.returncode == 0, r.stdout + r.stderr
    rmse = {m.group(1): float(m.group(2)) for m in re.finditer(r"tracks (\w+) \(RMSE\): rmse ([0-9.e-]+)", r.stdout)}
    assert set(rmse) == {"x", "y", "z", "yaw"}
    assert rmse["x"] < 0.3 and rmse["y"] < 0.3 and rmse["z"] < 0.15 and rmse["yaw"] < 0.1


def test_hover_scenario_with_a_duration_prints_its_real_time_factor():
    r = _sitl("--scenario", "hover", "--speed", "0", "--duration", "60")
    assert r.returncode == 0, r.stdout + r.stderr
    m = re.search(r"60\.0 s of vehicle time in ([0-9.]+) s wall \(([0-9.]+)x\)", r.stdout)
    assert m, r.stdout
    print(f"hover 60 s at --speed 0: {m.group(2)}x real time")
    assert "fcu real-time factor" in r.stdout and r.stdout.strip().endswith("PASS")


def test_unknown_scenario_is_one_clear_line():
    r = _sitl("--scenario", "no-such-flight")
    assert r.returncode == 2 and "no scenario 'no-such-flight'" in r.stderr and "Traceback" not in r.stderr
