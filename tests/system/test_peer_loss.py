"""A process whose peer vanishes says so and exits non-zero (sim) or fails safe (fcu); never a hang."""

import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from fcuemu.tools.launcher import ProcessGroup
from fcuemu.tools.vehicle_spec import VehicleSpec, start_vehicle


def _start(peer_timeout_s=1.0):
    group = ProcessGroup(stderr=subprocess.PIPE)
    v = start_vehicle(VehicleSpec(instance="auto", speed=1.0, peer_timeout_s=peer_timeout_s), group)
    return group, v


def _wait_exit(proc, timeout_s):
    deadline = time.monotonic() + timeout_s
    while proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    return proc.poll()


def _diagnose(proc) -> str:
    """What a process that did not exit is doing: its scheduler state and what it has said so far."""
    try:
        with open(f"/proc/{proc.pid}/stat") as f:
            state = f.read().split(")")[-1].split()[0]
        with open(f"/proc/{proc.pid}/wchan") as f:
            wchan = f.read()
    except OSError as e:
        state, wchan = "?", str(e)
    os.set_blocking(proc.stderr.fileno(), False)
    try:
        err = proc.stderr.read() or ""
    except (OSError, TypeError):
        err = ""
    return f"state {state}, waiting in {wchan!r}; stderr: {err[-2000:]!r}"


def test_fcu_reports_a_killed_sim_within_a_second_and_exits():
    group, v = _start()
    try:
        time.sleep(0.5)  # let lockstep run (real time, speed 1)
        sim, fcu = group.children["sim"], group.children["fcu"]
        t0 = time.monotonic()
        os.kill(sim.pid, signal.SIGKILL)
        rc = _wait_exit(fcu.proc, 5.0)
        elapsed = time.monotonic() - t0
        assert rc == 3, f"fcu exit status {rc}: " + (_diagnose(fcu.proc) if rc is None else "")
        assert elapsed < 2.0, f"fcu took {elapsed:.2f} s to notice"
        err = fcu.proc.stderr.read()
        assert "simulator lost" in err
    finally:
        group.stop()


def test_a_sim_taking_over_the_dead_sims_port_does_not_adopt_its_fcu():
    """Instance "auto" hands the next sim the first free port: a killed sim's. That sim must wait
    for its own fcu (the launcher pairs them), so the orphaned fcu still notices its loss."""
    group, v = _start()
    intruder = None
    try:
        time.sleep(0.5)
        sim, fcu = group.children["sim"], group.children["fcu"]
        t0 = time.monotonic()
        os.kill(sim.pid, signal.SIGKILL)
        sim.proc.wait()
        intruder = subprocess.Popen([sys.executable, "-m", "fcuemu.sim", "--instance", str(v.instance), "--pair-token", "7",
                                     "--connect-timeout", "10"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                    text=True, start_new_session=True)
        if "ready" not in intruder.stdout.readline():  # bound to the dead sim's port, or
            # a sim of a test running beside this one took the port first: an intruder all the same.
            assert intruder.wait(5) == 2 and "Address already in use" in intruder.stderr.read()
        rc = _wait_exit(fcu.proc, 5.0)
        assert rc == 3, f"fcu exit status {rc}: " + (_diagnose(fcu.proc) if rc is None else "")
        assert time.monotonic() - t0 < 2.5
        assert "simulator lost" in fcu.proc.stderr.read()
    finally:
        if intruder is not None and intruder.poll() is None:
            os.killpg(intruder.pid, signal.SIGKILL)
            intruder.wait()
        group.stop()


def test_sim_exits_with_a_clear_message_when_the_fcu_is_killed():
    group, v = _start()
    try:
        time.sleep(0.5)
        sim, fcu = group.children["sim"], group.children["fcu"]
        os.kill(fcu.pid, signal.SIGKILL)
        rc = _wait_exit(sim.proc, 5.0)
        assert rc == 3
        assert "firmware (fcu) silent" in sim.proc.stderr.read()
    finally:
        group.stop()


@pytest.mark.parametrize("victim", ["sim", "fcu"])
def test_sitl_launcher_exits_nonzero_naming_the_dead_process(victim):
    proc = subprocess.Popen([sys.executable, "-m", "fcuemu.tools.cli", "sitl", "--instance", "auto", "--speed", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        line = proc.stdout.readline()
        assert "ready" in line, line
        children = subprocess.run(["ps", "-o", "pid=,args=", "--ppid", str(proc.pid)], capture_output=True,
                                  text=True).stdout.splitlines()
        pid = next(int(c.split()[0]) for c in children if f"tools.child {victim}" in c)
        os.kill(pid, signal.SIGKILL)
        out, err = proc.communicate(timeout=10)
        assert proc.returncode == 3
        assert f"{victim} exited unexpectedly" in err
        # No orphans: the other child is gone too.
        left = subprocess.run(["ps", "-o", "pid=", "--ppid", str(proc.pid)], capture_output=True, text=True).stdout
        assert not left.strip()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


@pytest.mark.parametrize("victim", ["sim", "fcu"])
def test_a_scenario_whose_process_dies_ends_in_one_line_naming_it(victim):
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # the fcu's extra link: it is flying once it talks
    listener.bind(("127.0.0.1", 0))
    listener.settimeout(30)
    proc = subprocess.Popen([sys.executable, "-m", "fcuemu.tools.cli", "sitl", "--scenario", "hover", "--duration",
                             "600", "--speed", "1", "--mavlink", f"udpout:127.0.0.1:{listener.getsockname()[1]}"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        listener.recv(65535)
        children = subprocess.run(["ps", "-o", "pid=,args=", "--ppid", str(proc.pid)], capture_output=True,
                                  text=True).stdout.splitlines()
        pid = next(int(c.split()[0]) for c in children if f"tools.child {victim} " in c + " ")
        os.kill(pid, signal.SIGKILL)
        out, err = proc.communicate(timeout=30)
        assert proc.returncode == 3, (out, err)
        assert "Traceback" not in err
        lines = [line for line in err.splitlines() if line.startswith("fcuemu sitl:")]
        assert len(lines) == 1 and f"scenario hover: {victim} exited with status -9" in lines[0], err
        left = subprocess.run(["ps", "-o", "pid=", "--ppid", str(proc.pid)], capture_output=True, text=True).stdout
        assert not left.strip()
    finally:
        listener.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def test_an_fcu_whose_simulator_never_answers_says_so_and_exits():
    proc = subprocess.Popen([sys.executable, "-m", "fcuemu.fcu", "--instance", "250", "--hil", "udpout:127.0.0.1:9",
                             "--hil-connect-timeout", "0.5", "--no-api-link", "--no-gcs-link"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=20)
        assert proc.returncode == 3, err
        assert "no simulator answered on udpout:127.0.0.1:9 within 0.5 s" in err
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
