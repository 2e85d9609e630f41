"""Children forked from a launcher that has their modules imported (tools/forked.py): the same
vehicle as exec'd children, step for step, and the same process as the launcher sees it."""

import os
import subprocess

import numpy as np
import pytest

from fcuemu.iolib.steplog import read
from fcuemu.tools import launcher
from fcuemu.tools.child import preload
from fcuemu.tools.forked import ForkedProcess
from fcuemu.tools.vehicle import SimVehicle, m
from fcuemu.tools.vehicle_spec import VehicleSpec


def _fly(log_dir: str, forked: bool, monkeypatch) -> dict:
    monkeypatch.setattr(launcher, "_forked", {"sim", "fcu"} if forked else set())
    seen = {}
    with SimVehicle(VehicleSpec(instance="auto", speed=0.0, seed=3, log_dir=log_dir, api_link=False,
                                gcs_link=False)) as v:
        for name, c in v.group.children.items():
            assert isinstance(c.proc, ForkedProcess) == forked
            with open(f"/proc/{c.pid}/cmdline", "rb") as f:
                cmdline = f.read().replace(b"\0", b" ").decode()
            seen[name] = {"cmdline": cmdline, "pgid": os.getpgid(c.pid), "pid": c.pid,
                          "ppid": int(open(f"/proc/{c.pid}/stat").read().rsplit(")", 1)[1].split()[1])}
        v.run_for(1.0)
        assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_ACCEPTED
        assert v.command(m.MAV_CMD_NAV_TAKEOFF) == m.MAV_RESULT_ACCEPTED
        v.run_to(4_000_000)
    for name, c in v.group.children.items():
        seen[name]["rc"] = c.proc.returncode
        seen[name]["summary"] = c.summary
    return seen


def test_a_forked_vehicle_flies_step_for_step_as_an_exec_d_one(tmp_path, monkeypatch):
    for program in ("sim", "fcu"):
        preload(program)
    exec_d = _fly(str(tmp_path / "exec"), False, monkeypatch)
    forked = _fly(str(tmp_path / "fork"), True, monkeypatch)
    for name in ("sim", "fcu"):
        f = forked[name]
        assert f"fcuemu.tools.child {name} " in f["cmdline"], f["cmdline"]  # what ps shows
        assert f["pgid"] == f["pid"] and f["ppid"] == os.getpid()  # its own group, our child
        assert f["rc"] == exec_d[name]["rc"] == 0 and f["summary"] and f["summary"]["rc"] == 0
    for log in ("sim_states.bin", "fcu_steps.bin"):
        a, b = read(str(tmp_path / "exec" / log)), read(str(tmp_path / "fork" / log))
        assert len(a["t_us"]) == len(b["t_us"]) == 1000
        for col in a:
            assert np.array_equal(a[col], b[col], equal_nan=True), f"{log}:{col}"


def test_a_forked_child_keeps_none_of_our_descriptors_and_reports_its_exit(tmp_path):
    leak = os.open(str(tmp_path / "ours"), os.O_WRONLY | os.O_CREAT)
    try:
        p = ForkedProcess(["vserial", "--baud", "0"])  # refused at once: a usage error, status 2
        with p.stdout:
            assert p.stdout.read() == ""  # the refusal goes to stderr; nothing on the event pipe
        assert p.wait(timeout=30) == 2 and p.poll() == 2 and p.returncode == 2
    finally:
        os.close(leak)
    q = ForkedProcess(["sim", "--instance", "auto", "--connect-timeout", "30"])  # waits for an fcu
    try:
        line = q.stdout.readline()
        assert '"event": "ready"' in line
        fds = {int(fd) for fd in os.listdir(f"/proc/{q.pid}/fd")}
        assert leak not in fds or os.readlink(f"/proc/{q.pid}/fd/{leak}") != str(tmp_path / "ours")
        assert q.poll() is None
        with pytest.raises(subprocess.TimeoutExpired):
            q.wait(timeout=0.05)
    finally:
        q.kill()
        assert q.wait(timeout=30) == -9
        q.stdout.close()
