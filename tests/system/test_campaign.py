"""`fcuemu campaign` end to end: real run processes, real sim + fcu processes, the report, the failure paths.

Every campaign here runs with FCUEMU_CAMPAIGN_TAG=<unique> in its environment; every process it
starts inherits it (run server, runs, sim, fcu, a local Ray), which is how these tests find what is
left of *their* campaign (`ps` + /proc/PID/environ), whatever else runs on the machine.
"""

from __future__ import annotations

import glob
import json
import os
import signal
import socket
import subprocess
import sys
import time
import uuid
import xml.etree.ElementTree as ET

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIXTURES = os.path.join(ROOT, "tests", "tools", "campaign", "fixtures")
SEEDS_WIND = os.path.join(FIXTURES, "seeds-wind.toml")


def campaign_file(tmp_path, runs: int, name: str = "c.toml") -> str:
    """The seeds-and-wind fixture with fewer runs (the same first runs: ids are a prefix)."""
    text = open(SEEDS_WIND).read().replace("runs = 200", f"runs = {runs}")
    text = text.replace('scenario = "hover-short.toml"', f'scenario = "{os.path.join(FIXTURES, "hover-short.toml")}"')
    p = tmp_path / name
    p.write_text(text)
    return str(p)


_DEFAULT_SIGNALS_EXEC = ("import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); "
                         "signal.signal(signal.SIGQUIT, signal.SIG_DFL); os.execv(sys.executable, [sys.executable] + sys.argv[1:])")


def tagged_processes(var: str, value: str) -> list:
    """(pid, ppid, command line) of every live process whose environment carries var=value."""
    needle = f"{var}={value}".encode()
    found = []
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/environ", "rb") as f:
                env = f.read().split(b"\0")
            with open(f"/proc/{name}/stat") as f:
                stat = f.read().rsplit(")", 1)[1].split()
            with open(f"/proc/{name}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace").strip()
        except OSError:
            continue
        if needle in env and stat[0] != "Z":
            found.append((int(name), int(stat[1]), cmd))
    return found


class Campaign:
    def __init__(self, *args: str, tmp: str):
        """`fcuemu campaign ARGS` with TMPDIR=`tmp`: the runs' scratch directories land there."""
        self.tag = uuid.uuid4().hex
        self.tmp = tmp
        os.makedirs(tmp, exist_ok=True)
        env = dict(os.environ, FCUEMU_CAMPAIGN_TAG=self.tag, PYTHONUNBUFFERED="1", TMPDIR=tmp)
        self.t0 = time.monotonic()
        # Ctrl-C and quit at their defaults, as in a terminal's foreground job: a suite started from
        # a background shell inherits them ignored, and Python keeps an ignored SIGINT ignored.
        argv = [sys.executable, "-c", _DEFAULT_SIGNALS_EXEC, "-m", "fcuemu.tools.cli", "campaign", *args]
        self.proc = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, start_new_session=True)  # its own group: a Ctrl-C goes to all of it

    def wait(self, timeout_s: float = 280.0):
        try:
            out, err = self.proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired as e:  # say what the campaign was doing: state, signal masks
            try:
                with open(f"/proc/{self.proc.pid}/status") as f:
                    status = [x.strip() for x in f if x.split(":")[0] in ("State", "SigPnd", "ShdPnd", "SigBlk",
                                                                           "SigIgn", "SigCgt")]
                with open(f"/proc/{self.proc.pid}/wchan") as f:
                    status.append("wchan: " + f.read())
            except OSError as oe:
                status = [str(oe)]
            raise AssertionError(f"campaign still running after {timeout_s} s: {status}; "
                                 f"stderr {(e.stderr or b'')[-1500:]!r}") from None
        finally:
            self.kill_leftovers()
        self.wall_s = time.monotonic() - self.t0
        return self.proc.returncode, out, err

    def processes(self) -> list:
        """(pid, ppid, command line) of every live process carrying this campaign's tag."""
        return tagged_processes("FCUEMU_CAMPAIGN_TAG", self.tag)

    def children_in_ps(self) -> list:
        """`ps`'s tools.child processes (sim, fcu) that belong to this campaign."""
        ps = subprocess.run(["ps", "-eo", "pid=,args="], capture_output=True, text=True, check=True).stdout
        ours = {pid for pid, _, _ in self.processes()}
        return [line.strip() for line in ps.splitlines()
                if "fcuemu.tools.child" in line and int(line.split()[0]) in ours]

    def wait_for(self, condition, timeout_s: float = 120.0, what: str = ""):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            got = condition()
            if got:
                return got
            if self.proc.poll() is not None:
                raise AssertionError(f"the campaign ended (status {self.proc.returncode}) before {what}: "
                                     f"{self.proc.stderr.read()[-2000:]}")
            time.sleep(0.02)
        raise AssertionError(f"timed out waiting for {what}")

    def scratch_left(self) -> list:
        return [d for d in os.listdir(self.tmp) if d.startswith("fcuemu-")]

    def kill_leftovers(self) -> None:
        for pid, _, _ in self.processes():
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def results(out: str) -> dict:
    got = {}
    for p in glob.glob(os.path.join(out, "[0-9]*-*.json")):
        with open(p) as f:
            r = json.load(f)
        got[r["run_id"]] = r
    return got


def comparable(r: dict) -> dict:
    """A result without what legitimately differs between two flights of the same run (wall times, how many
    attempts, the lockstep counters, and the code fingerprint, which an edit elsewhere in a shared work tree
    changes). The counters say how often the sim re-sent a step to an fcu that stalled > 100 ms (a loaded
    machine); a re-sent step is idempotent (the fcu answers a repeated sample from cache and drops the GPS
    and battery that came with it again), so the flight itself must not differ: every run is compared."""
    return {k: v for k, v in r.items() if k not in ("timing", "attempts", "previous_errors", "code", "lockstep")}


def test_200_runs_over_seeds_and_wind_pass_on_2_cores_and_the_report_shows_the_distributions(tmp_path):
    # 200 PIL runs take ~4.5 min on this 2-core machine (BENCHMARKS.md), so the 200-run campaign is
    # MIL; the PIL campaign below flies the same first runs on the processes.
    out = str(tmp_path / "out")
    c = Campaign(SEEDS_WIND, "--mil", "--jobs", "2", "--out", out, tmp=str(tmp_path / "tmp"))
    rc, stdout, stderr = c.wait()
    print(f"200 MIL runs on 2 cores: {c.wall_s:.1f} s wall")
    assert rc == 0, stderr[-3000:] + stdout[-3000:]
    got = results(out)
    assert len(got) == 200 and all(r["status"] == "pass" for r in got.values())
    assert len(glob.glob(os.path.join(out, "[0-9]*-*.npz"))) == 200
    rep = json.load(open(os.path.join(out, "report.json")))
    assert rep["counts"] == {"pass": 200, "fail": 0, "error": 0, "missing": 0}
    assert rep["pass_rate_95"][0] > 0.98
    for name in ("x_rmse_m", "y_rmse_m", "alt_max_err_m"):
        d = rep["metrics"][name]
        assert d["n"] == 200 and sum(d["histogram"]["counts"]) == 200
        assert d["min"] <= d["p5"] <= d["p50"] <= d["p95"] <= d["max"]
        assert d["max"] > d["min"]  # the wind really varies the flights
    md = open(os.path.join(out, "report.md")).read()
    assert "## Metrics" in md and "| x_rmse_m | 200 |" in md and "pass rate: **100.0 %**" in md
    assert os.path.getsize(os.path.join(out, "report.png")) > 20_000
    suite = ET.parse(os.path.join(out, "junit.xml")).getroot().find("testsuite")
    assert suite.get("tests") == "200" and suite.get("failures") == "0" and len(suite.findall("testcase")) == 200
    assert "200 runs in" in stdout and "runs/min" in stdout
    assert not c.processes() and not c.scratch_left()


def test_a_pil_campaign_on_the_processes_passes_and_reports(tmp_path):
    out = str(tmp_path / "out")
    c = Campaign(campaign_file(tmp_path, 16), "--jobs", "2", "--out", out, tmp=str(tmp_path / "tmp"))
    rc, stdout, stderr = c.wait()
    print(f"16 PIL runs on 2 cores: {c.wall_s:.1f} s wall")
    assert rc == 0, stderr[-3000:] + stdout[-3000:]
    got = results(out)
    assert len(got) == 16 and all(r["status"] == "pass" and r["mode"] == "pil" for r in got.values())
    rep = json.load(open(os.path.join(out, "report.json")))
    assert rep["mode"] == "pil" and rep["metrics"]["x_rmse_m"]["n"] == 16
    w = rep["worst"][0]
    assert w["repro"][0].endswith(f"--only {w['run_id']}") and "fcuemu sitl --scenario" in w["repro"][1]
    assert not c.processes() and not c.scratch_left()


def _kill_when_flying(c: Campaign, victim: str, avoid_runs=()) -> tuple:
    """SIGKILL a run's fcu process, or the run process itself (the fcu's parent); returns (pid, run pid)."""
    def fcu():
        for pid, ppid, cmd in c.processes():
            if "tools.child fcu" in cmd and ppid not in avoid_runs:
                return pid, ppid
        return None

    pid, run_pid = c.wait_for(fcu, what="a run's fcu process")
    os.kill(pid if victim == "fcu" else run_pid, signal.SIGKILL)
    return pid, run_pid


def test_kill_9_of_a_runs_processes_fails_that_run_only_leaves_no_orphan_and_resume_reruns_it(tmp_path):
    out = str(tmp_path / "out")
    f = campaign_file(tmp_path, 6)
    c = Campaign(f, "--jobs", "2", "--out", out, "--retries", "0", tmp=str(tmp_path / "tmp"))
    _, first_run = _kill_when_flying(c, "fcu")
    _kill_when_flying(c, "run", avoid_runs={first_run})
    rc, stdout, stderr = c.wait()
    assert rc == 1, stderr[-3000:]
    got = results(out)
    assert len(got) == 6, "the campaign went on after the kills"
    errors = sorted(r["error"] for r in got.values() if r["status"] == "error")
    assert len(errors) == 2 and sum(r["status"] == "pass" for r in got.values()) == 4, errors
    assert any("fcu" in e for e in errors), errors
    assert any("run process killed by SIGKILL" in e for e in errors), errors
    assert not c.children_in_ps() and not c.processes()
    left = c.scratch_left()
    assert not left, [(d, os.listdir(os.path.join(c.tmp, d))) for d in left]
    # --resume runs the two errored runs again, and only those
    before = {p: os.stat(p).st_mtime_ns for p in glob.glob(os.path.join(out, "[0-9]*-*.json"))}
    c2 = Campaign(f, "--jobs", "2", "--out", out, "--resume", tmp=str(tmp_path / "tmp"))
    rc, stdout, stderr = c2.wait()
    assert rc == 0, stderr[-3000:]
    assert "4 already finished, 2 to run" in stderr
    changed = [p for p in before if os.stat(p).st_mtime_ns != before[p]]
    assert len(changed) == 2 and all(results(out)[os.path.basename(p)[:-5]]["status"] == "pass" for p in changed)
    assert not c2.processes() and not c2.scratch_left()


def test_kill_9_of_a_runs_fcu_is_retried_and_the_campaign_passes(tmp_path):
    out = str(tmp_path / "out")
    c = Campaign(campaign_file(tmp_path, 4), "--jobs", "2", "--out", out, "--retries", "1",
                 tmp=str(tmp_path / "tmp"))
    _kill_when_flying(c, "fcu")
    rc, stdout, stderr = c.wait()
    assert rc == 0, stderr[-3000:]
    got = results(out)
    retried = [r for r in got.values() if r.get("attempts") == 2]
    assert len(retried) == 1 and "fcu" in retried[0]["previous_errors"][0]
    assert all(r["status"] == "pass" for r in got.values())
    assert not c.children_in_ps() and not c.processes()
    left = c.scratch_left()
    assert not left, [(d, os.listdir(os.path.join(c.tmp, d))) for d in left]


def test_ctrl_c_stops_every_process_within_2_s_and_resume_finishes_only_the_missing_runs(tmp_path):
    out = str(tmp_path / "out")
    f = campaign_file(tmp_path, 12)
    c = Campaign(f, "--jobs", "2", "--out", out, tmp=str(tmp_path / "tmp"))
    c.wait_for(lambda: len(results(out)) >= 2 and len(c.children_in_ps()) >= 2,
               what="two finished runs and runs in flight")
    t0 = time.monotonic()
    os.killpg(c.proc.pid, signal.SIGINT)  # what a terminal does on Ctrl-C: the whole foreground group
    while c.processes() and time.monotonic() - t0 < 5.0:
        time.sleep(0.01)
    gone_s = time.monotonic() - t0
    left = c.processes()
    rc, stdout, stderr = c.wait(10.0)
    assert not left, f"left after {gone_s:.2f} s: {left}"
    assert gone_s < 2.0, f"processes took {gone_s:.2f} s to go"
    assert rc == 130 and "--resume" in stderr
    done = results(out)
    assert 2 <= len(done) < 12 and all(r["status"] == "pass" for r in done.values())
    assert not c.scratch_left()
    before = {rid: os.stat(os.path.join(out, f"{rid}.json")) for rid in done}
    c2 = Campaign(f, "--jobs", "2", "--out", out, "--resume", tmp=str(tmp_path / "tmp"))
    rc, stdout, stderr = c2.wait()
    assert rc == 0, stderr[-3000:]
    assert f"{len(done)} already finished, {12 - len(done)} to run" in stderr
    assert f"{12 - len(done)} runs in" in stdout
    after = results(out)
    assert len(after) == 12 and all(r["status"] == "pass" for r in after.values())
    for rid, st in before.items():  # the finished runs were not flown again
        now = os.stat(os.path.join(out, f"{rid}.json"))
        assert (now.st_ino, now.st_mtime_ns) == (st.st_ino, st.st_mtime_ns)
    assert not c2.processes() and not c2.scratch_left()


def test_the_ray_engine_gives_the_same_per_run_results_as_the_local_engine(tmp_path):
    pytest.importorskip("ray", reason="Ray is not installed (pip install 'fcuemu[cluster]'); "
                                      "the local-Ray engine test needs it")
    f = campaign_file(tmp_path, 6)
    local, ray_out = str(tmp_path / "local"), str(tmp_path / "ray")
    a = Campaign(f, "--jobs", "2", "--out", local, tmp=str(tmp_path / "tmp"))
    rc_a, _, err_a = a.wait()
    b = Campaign(f, "--engine", "ray", "--jobs", "2", "--out", ray_out, tmp=str(tmp_path / "tmp"))
    rc_b, out_b, err_b = b.wait()
    assert rc_a == 0, err_a[-3000:]
    assert rc_b == 0, err_b[-3000:]
    assert "on ray x2" in out_b
    ra, rb = results(local), results(ray_out)
    assert sorted(ra) == sorted(rb) and len(ra) == 6
    print("lockstep counters (local, ray):", {rid: (ra[rid].get("lockstep"), rb[rid].get("lockstep")) for rid in ra})
    for rid in ra:
        assert comparable(ra[rid]) == comparable(rb[rid]), rid
        assert rb[rid]["timing"]["engine"] == "ray"
        sa, sb = np.load(os.path.join(local, f"{rid}.npz")), np.load(os.path.join(ray_out, f"{rid}.npz"))
        assert sorted(sa.files) == sorted(sb.files)
        for k in sa.files:
            assert np.array_equal(sa[k], sb[k], equal_nan=True), (rid, k)
    assert not b.processes(), "the local Ray left processes behind"
    assert not b.scratch_left()


def _need_ray():
    pytest.importorskip("ray", reason="Ray is not installed (pip install 'fcuemu[cluster]'); "
                                      "the local-Ray engine test needs it")


def test_ray_a_killed_worker_is_retried_recorded_and_leaves_no_orphan(tmp_path):
    _need_ray()
    out = str(tmp_path / "out")
    c = Campaign(campaign_file(tmp_path, 4), "--engine", "ray", "--jobs", "2", "--out", out, "--retries", "1",
                 tmp=str(tmp_path / "tmp"))

    def worker_of_a_flying_run():
        procs = c.processes()
        by_pid = {pid: (ppid, cmd) for pid, ppid, cmd in procs}
        for pid, ppid, cmd in procs:
            if "tools.child fcu" in cmd:  # fcu <- run process <- zygote <- Ray worker
                run = by_pid.get(ppid)
                zyg = by_pid.get(run[0]) if run else None
                if zyg and zyg[0] in by_pid and "ray::" in by_pid[zyg[0]][1]:
                    return zyg[0]
        return None

    worker = c.wait_for(worker_of_a_flying_run, what="a Ray worker flying a run")
    os.kill(worker, signal.SIGKILL)
    rc, stdout, stderr = c.wait()
    assert rc == 0, stderr[-3000:]
    got = results(out)
    assert len(got) == 4 and all(r["status"] == "pass" for r in got.values())
    retried = [r for r in got.values() if r["attempts"] == 2]
    assert len(retried) == 1 and retried[0]["previous_errors"][0].startswith("ray: "), retried
    assert f"retried after an error: 1 run: `{retried[0]['run_id']}`" in stdout, stdout
    assert not c.children_in_ps() and not c.processes()
    left = c.scratch_left()
    assert not left, [(d, os.listdir(os.path.join(c.tmp, d))) for d in left]


def test_ray_ctrl_c_stops_every_process_within_2_s(tmp_path):
    _need_ray()
    out = str(tmp_path / "out")
    c = Campaign(campaign_file(tmp_path, 12), "--engine", "ray", "--jobs", "2", "--out", out,
                 tmp=str(tmp_path / "tmp"))
    c.wait_for(lambda: len(results(out)) >= 1 and len(c.children_in_ps()) >= 2, timeout_s=180,
               what="a finished run and runs in flight")
    t0 = time.monotonic()
    os.killpg(c.proc.pid, signal.SIGINT)
    while c.processes() and time.monotonic() - t0 < 10.0:
        time.sleep(0.01)
    gone_s = time.monotonic() - t0
    left = c.processes()
    rc, stdout, stderr = c.wait(10.0)
    assert not left, f"left after {gone_s:.2f} s: {left}"
    assert gone_s < 2.0, f"processes took {gone_s:.2f} s to go"
    assert rc == 130, stderr[-3000:]
    assert not c.scratch_left()


def test_a_bad_or_unreachable_ray_address_fails_in_one_line_at_once(tmp_path):
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        dead = f"127.0.0.1:{s.getsockname()[1]}"
    f = campaign_file(tmp_path, 2)
    cases = [
        (["--engine", "ray", "--address", dead], {}, f"argument --address: no Ray cluster at {dead} (connection refused)"),
        (["--engine", "ray"], {"RAY_ADDRESS": dead}, f"RAY_ADDRESS: no Ray cluster at {dead} (connection refused)"),
        (["--engine", "ray", "--address", "10.1.2.3"], {}, "argument --address: 'auto', HOST:PORT"),
        (["--engine", "ray", "--address", "h:70000"], {}, "argument --address: 'auto', HOST:PORT"),
        (["--engine", "ray"], {"RAY_ADDRESS": "ray://"}, "RAY_ADDRESS: 'auto', HOST:PORT"),
        (["--address", dead], {}, "argument --address: a Ray cluster's address, for --engine ray"),
    ]
    for args, env, message in cases:
        out = str(tmp_path / "out")
        t0 = time.monotonic()
        r = subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "campaign", f, "--mil", "--out", out, *args],
                           cwd=ROOT, env=dict(os.environ, **env), capture_output=True, text=True, timeout=60)
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1 and message in lines[0], (args, env, r.stderr)
        assert lines[0].startswith("fcuemu campaign: ") and "Traceback" not in r.stderr
        assert time.monotonic() - t0 < 30 and not os.path.exists(out), (args, "wrote results or took too long")
