"""Every example script, with both Python bindings, flies an fcuemu vehicle unmodified.

Each test starts a fresh vehicle (instance "auto", so its API link sends to
127.0.0.1:14540+instance and tests run in parallel), runs the example as a subprocess
exactly as a user would (`python examples/<binding>/<name>.py udpin://0.0.0.0:PORT`)
and checks its exit status and the milestones it prints. MAVSDK's connect-to-armable
time is printed (run with -s, or see the -rA summary).

Speed factors: MAVSDK streams offboard setpoints at 20 Hz and heartbeats at 1 Hz of
*wall* time, while the vehicle counts COM_OF_LOSS_T (1 s) and COM_DL_LOSS_T in vehicle
time. The offboard examples therefore run at speed 4 (a setpoint every 0.2 vehicle seconds, a
250 ms wall-clock hiccup still tolerated), and so does follow_me (its target walks in wall time,
a report every 0.25 wall seconds, and the vehicle counts a target lost after 3 vehicle seconds);
the others at higher speeds (a speed the machine cannot reach just runs as fast as it can,
lockstep keeps it exact).
"""

from __future__ import annotations

import os
import pathlib
import re
import subprocess
import sys
import time

import pytest

pytest.importorskip("mavsdk.asyncio")
pytest.importorskip("mavsdk_grpc")

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

# name -> (speed factor, wall timeout s, lines the script must print)
CASES = {
    "takeoff_and_land": (8.0, 90, ["connect-to-armable", "armed; taking off", "in air at", "takeoff complete",
                                   "landed and disarmed"]),
    "mission": (10.0, 150, ["connect-to-armable", "mission read back intact", "mission progress 1/4",
                            "mission progress 4/4", "mission finished", "returning to launch",
                            "landed and disarmed"]),
    "orbit": (8.0, 150, ["connect-to-armable", "in air at", "(PX4's POSCTL.ORBIT)", "on the circle",
                         "deg round clockwise", "left the orbit: HOLD", "landed and disarmed"]),
    "follow_me": (4.0, 150, ["connect-to-armable", "follow config: 8 m at 180 deg, 10 m high", "FOLLOW_ME",
                             "target walked 12 m north", "behind the target", "follow me stopped: HOLD",
                             "landed and disarmed"]),
    "offboard_position": (4.0, 120, ["connect-to-armable", "starting offboard", "reached N 8 E 0",
                                     "reached N 0 E 0", "stopping offboard", "landed and disarmed"]),
    "offboard_velocity": (4.0, 120, ["connect-to-armable", "starting offboard", "10 m north", "turned from",
                                     "stopped", "landed and disarmed"]),
    "telemetry": (4.0, 60, ["connect-to-armable", "position:", "home:", "battery:", "gps:", "landed state:"]),
    "params": (4.0, 60, ["reads back 7.5", "reads back 2", "out-of-range set refused", "still 7.5", "restored"]),
    "geofence": (8.0, 150, ["geofence uploaded and read back", "vehicle says: Geofence breached", "Hold",
                            "returned, landed and disarmed", "geofence cleared"]),
    "rally": (8.0, 150, ["rally point uploaded and read back", "45 m out; returning", "from the rally point"]),
    "failure": (4.0, 120, ["not modelled) refused: UNSUPPORTED",
                           "GPS off injected", "vehicle says: Failsafe: position estimate lost", "landing without GPS",
                           "landed and disarmed", "GPS restored"]),
    # These need the vehicle's state folder (flight logs, the FTP root): a temporary one each.
    "log_files": (4.0, 90, ["armed: the vehicle logs", "1 logs on the vehicle", "downloaded log 0",
                            "ULog topics:", "vehicle_attitude"]),
    "ftp": (4.0, 90, ["/fs/microsd: log, params", "CRC32 on the vehicle matches", "downloaded back intact",
                      "removed", "@PARAM/param.pck:"]),
    "shell": (4.0, 60, ["NuttShell", "HW arch: FCUEMU_SITL", "MPC_XY_VEL_MAX", "TOPIC: vehicle_attitude",
                        "arming state: STANDBY", "transfers"]),
    "calibration": (10.0, 240, ["gyro calibration done", "back orientation detected", "accelerometer calibration done",
                                "magnetometer calibration done", "level horizon calibration done",
                                "CAL_ACC0_{XOFF"]),
    # seed 002's navigation: the vehicle has seed002-avoidance's obstacles and range sensor
    "avoidance": (4.0, 240, ["connect-to-armable", "range image: 72 sectors of 5 deg", "in air at",
                             "detected an obstacle at N", "boundary point", "reached the goal N 25 E 0 (2 obstacles passed)",
                             "landed and disarmed"]),
}
STATEFUL = {"log_files", "ftp", "shell", "calibration"}
NATIVE_ONLY = {"avoidance"}  # reads OBSTACLE_DISTANCE with the native binding's MavlinkDirect plugin


def _world(name: str):
    """The vehicle's world for an example that needs one (the built-in scenario's)."""
    if name != "avoidance":
        return None
    from fcuemu.tools.scenario.format import load

    return load("seed002-avoidance").world_doc()


def _run_example(binding: str, name: str, v) -> tuple[str, float]:
    speed, timeout_s, _ = CASES[name]
    script = EXAMPLES / binding / f"{name}.py"
    url = f"udpin://0.0.0.0:{14540 + v.instance}"
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)  # the example must stand on its own (plus the installed bindings)
    t0 = time.monotonic()
    try:
        extra = [str(v.spec.state_dir)] if name == "log_files" else []  # where the download goes
        proc = subprocess.run([sys.executable, str(script), url, *extra], stdin=subprocess.DEVNULL,
                              capture_output=True, text=True, timeout=timeout_s, env=env, cwd=str(ROOT))
    except subprocess.TimeoutExpired as e:
        out = (e.stdout or b"").decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        pytest.fail(f"{binding}/{name}.py did not finish in {timeout_s} s:\n{_tail(out)}")
    wall = time.monotonic() - t0
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, f"{binding}/{name}.py exited {proc.returncode}:\n{_tail(out)}"
    return out, wall


def _tail(out: str, n: int = 60) -> str:
    lines = [ln for ln in out.splitlines() if "|Debug]" not in ln]
    return "\n".join(lines[-n:])


@pytest.mark.parametrize("binding, name", [(b, n) for n in CASES for b in ("native", "grpc")
                                           if b == "native" or n not in NATIVE_ONLY])
def test_example(binding, name, vehicle_factory, tmp_path):
    speed, _, milestones = CASES[name]
    v = vehicle_factory(speed=speed, state_dir=str(tmp_path / "state") if name in STATEFUL else None,
                        world=_world(name))
    out, wall = _run_example(binding, name, v)
    for text in milestones:
        assert text in out, f"{binding}/{name}.py never printed {text!r}:\n{_tail(out)}"
    assert re.search(r"^OK$", out, re.M), _tail(out)
    m = re.search(r"connect-to-armable ([0-9.]+) s", out)
    armable = f", MAVSDK connect-to-armable {m.group(1)} s" if m else ""
    print(f"\n{binding}/{name}.py: OK in {wall:.1f} s wall at speed {speed:g}{armable}")
