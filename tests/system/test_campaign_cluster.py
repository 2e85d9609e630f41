"""`fcuemu campaign --engine ray --address` on a real two-node Ray cluster on this machine.

The cluster is two `ray start --block` processes from this environment, each in its own session:
a head (1 CPU) and a second node (1 CPU) that joins it, both on the loopback address 127.0.0.2
(Ray turns 127.0.0.1 into the machine's network address, 127.0.0.2 it keeps), every port the
kernel's choice or a free one picked here, their files under a short /tmp directory of their own.
Every process of theirs carries FCUEMU_TEST_RAY_NODE=<node tag> in its environment (workers, run
servers and runs inherit it), which is how the test finds, kills and checks *its* cluster and
nothing else: other Ray clusters on the machine are never touched (no `ray stop`).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import uuid

import numpy as np
import pytest

from fcuemu.tools.campaign.execute import SCRATCH_PREFIX, sweep_stale_scratch

from .test_campaign import Campaign, campaign_file, comparable, results, tagged_processes

pytest.importorskip("ray", reason="Ray is not installed (pip install 'fcuemu[cluster]'); the cluster tests need it")

RAY = os.path.join(os.path.dirname(sys.executable), "ray")
HOST = "127.0.0.2"
NODE_TAG = "FCUEMU_TEST_RAY_NODE"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def _tagged(tag: str) -> list:
    """(pid, command line) of every live process whose environment carries NODE_TAG=tag."""
    return [(pid, cmd) for pid, _, cmd in tagged_processes(NODE_TAG, tag)]


def _wait(condition, timeout_s: float, what: str):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        got = condition()
        if got:
            return got
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout_s:g} s waiting for {what}")


class Node:
    def __init__(self, cluster: "Cluster", name: str, args: list, env: dict | None = None):
        self.name = name
        self.tag = f"{cluster.tag}-{name}"
        self.log_path = os.path.join(cluster.temp_dir, f"{name}.log")
        env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0", TMPDIR=cluster.scratch, **(env or {}),
                   **{NODE_TAG: self.tag})
        env.pop("RAY_ADDRESS", None)
        with open(self.log_path, "wb") as log:
            self.proc = subprocess.Popen(
                [RAY, "start", *args, "--node-ip-address", HOST, "--num-cpus", "1", "--block",
                 "--disable-usage-stats", "--object-store-memory", str(80 * 1024 * 1024),
                 "--dashboard-agent-listen-port", str(_free_port()), "--temp-dir", cluster.temp_dir],
                env=env, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)

    def processes(self) -> list:
        return _tagged(self.tag)

    def kill_group(self) -> None:
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.proc.wait()

    def kill(self) -> None:
        """SIGKILL the node: its `ray start` process group (raylet, agents), then every process of its own."""
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        for pid, _ in self.processes():
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self.proc.wait()

    def log(self) -> str:
        with open(self.log_path, errors="replace") as f:
            return f.read()[-2000:]


class Cluster:
    """A head and a second node, both `ray start --block`; `stop()` kills exactly their processes."""

    def __init__(self):
        self.tag = uuid.uuid4().hex
        # short: Ray's Unix socket paths (<= 107 bytes) live under the temp dir
        self.temp_dir = tempfile.mkdtemp(prefix="r", dir="/tmp")
        self.scratch = os.path.join(self.temp_dir, "tmp")  # the nodes' TMPDIR: where their runs' scratch goes
        os.makedirs(self.scratch)
        self.port = _free_port()
        self.address = f"{HOST}:{self.port}"
        self.nodes: list = []
        # The head's GCS declares a node dead after its health checks fail: 5 x 3 s by default, here
        # 3 x 0.5 s (the same mechanism, sooner: the campaign waits for it before it retries)
        self.head = self._add("head", ["--head", "--port", str(self.port), "--include-dashboard=false",
                                       "--ray-client-server-port", str(_free_port())],
                              env={"RAY_health_check_period_ms": "500", "RAY_health_check_failure_threshold": "3"})
        self.worker = self._add("worker", ["--address", self.address])
        self.node_ids = _wait(lambda: self._alive(2), 120, f"two alive Ray nodes at {self.address}:\n"
                              + self.head.log() + self.worker.log())
        self.head_id = self._id_of("head")

    def _add(self, name: str, args: list, env: dict | None = None) -> Node:
        node = Node(self, name, args, env)
        self.nodes.append(node)
        return node

    def _alive(self, n: int):
        """The alive nodes' ids when there are `n` of them (`ray status` reads the cluster's GCS)."""
        for node in self.nodes:
            if node.proc.poll() is not None:
                raise AssertionError(f"ray start {node.name} exited with {node.proc.returncode}:\n{node.log()}")
        r = subprocess.run([RAY, "status", "--address", self.address], capture_output=True, text=True, timeout=60,
                           env={k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"})
        active = r.stdout.split("Active:", 1)[-1].split("Pending:", 1)[0] if "Active:" in r.stdout else ""
        ids = [w.removeprefix("node_") for w in active.split() if w.startswith("node_")]
        return ids if len(ids) == n else None

    def _id_of(self, name: str) -> str:
        """The Ray node id of one of our nodes (from its raylet's command line)."""
        for _, cmd in self.nodes[[n.name for n in self.nodes].index(name)].processes():
            if "/raylet " in cmd and "--node_id=" in cmd:
                return cmd.split("--node_id=", 1)[1].split()[0]
        raise AssertionError(f"no raylet for the {name} node")

    def stop(self) -> None:
        for node in reversed(self.nodes):
            node.kill()
        shutil.rmtree(self.temp_dir, ignore_errors=True)


@pytest.fixture(scope="module")
def cluster():
    t0 = time.monotonic()
    c = Cluster()
    print(f"two-node Ray cluster up in {time.monotonic() - t0:.1f} s at {c.address}")
    try:
        yield c
    finally:
        c.stop()
        left = _tagged(c.head.tag) + _tagged(c.worker.tag)
        assert not left, f"the cluster left processes: {left}"


def test_a_cluster_campaign_runs_on_both_nodes_with_the_local_engines_results(cluster, tmp_path):
    f = campaign_file(tmp_path, 4)
    on_cluster, local = str(tmp_path / "cluster"), str(tmp_path / "local")
    a = Campaign(f, "--engine", "ray", "--address", cluster.address, "--out", on_cluster, tmp=str(tmp_path / "tmp"))
    rc_a, out_a, err_a = a.wait(120)
    b = Campaign(f, "--jobs", "2", "--out", local, tmp=str(tmp_path / "tmp"))
    rc_b, _, err_b = b.wait(120)
    print(f"4 PIL runs: cluster {a.wall_s:.1f} s, local {b.wall_s:.1f} s")
    assert rc_a == 0, err_a[-3000:] + out_a[-2000:]
    assert rc_b == 0, err_b[-3000:]
    assert "on ray x2" in out_a
    ra, rb = results(on_cluster), results(local)
    assert sorted(ra) == sorted(rb) and len(ra) == 4
    for rid in ra:
        assert comparable(ra[rid]) == comparable(rb[rid]), rid
        assert ra[rid]["timing"]["engine"] == "ray" and ra[rid]["attempts"] == 1
        sa, sb = np.load(os.path.join(on_cluster, f"{rid}.npz")), np.load(os.path.join(local, f"{rid}.npz"))
        assert sorted(sa.files) == sorted(sb.files)
        for k in sa.files:
            assert np.array_equal(sa[k], sb[k], equal_nan=True), (rid, k)
    nodes = {r["timing"]["node"] for r in ra.values()}
    assert nodes == set(cluster.node_ids), (nodes, cluster.node_ids)  # both nodes flew runs
    assert not a.scratch_left(), "the driver left its staged package"
    assert not os.listdir(cluster.scratch), "a node left a run's scratch"


def test_a_lost_node_loses_no_run_its_runs_are_retried_on_the_other_and_the_summary_says_so(cluster, tmp_path):
    out = str(tmp_path / "out")
    worker = cluster.worker
    c = Campaign(campaign_file(tmp_path, 8), "--mil", "--engine", "ray", "--address", cluster.address,
                 "--out", out, "--retries", "1", tmp=str(tmp_path / "tmp"))

    def flying_on_worker():
        """(pid, run id) of a run process (a zygote's child) on the second node, once a run has finished."""
        if not results(out):
            return None
        procs = worker.processes()
        zygotes = {pid for pid, cmd in procs if "fcuemu.tools.campaign.zygote" in cmd}
        for pid, _ in procs:
            try:
                with open(f"/proc/{pid}/stat") as fh:
                    ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
                log = os.readlink(f"/proc/{pid}/fd/2")  # <scratch>/run.log, the scratch named after the run
            except OSError:
                continue
            name = os.path.basename(os.path.dirname(log))
            if ppid in zygotes and name.startswith(SCRATCH_PREFIX):
                return pid, name[len(SCRATCH_PREFIX):].rsplit("-", 1)[0]
        return None

    run_pid, lost_run = c.wait_for(flying_on_worker, timeout_s=90, what="a finished run and one flying on node 2")
    os.kill(run_pid, signal.SIGSTOP)  # it cannot finish before its node is gone
    before = set(results(out))
    t_kill = time.monotonic()
    worker.kill_group()  # the node's `ray start` process group: its raylet, object store, agents
    os.kill(run_pid, signal.SIGCONT)  # what is left of the node must go by itself
    _wait(lambda: not worker.processes(), 30, "the lost node's workers, run servers and runs to go by themselves")
    rc, stdout, stderr = c.wait(120)
    print(f"campaign done {time.monotonic() - t_kill:.1f} s after the node's loss")
    assert rc == 0, stderr[-3000:] + stdout[-2000:]
    got = results(out)
    assert lost_run not in before and lost_run in got
    assert len(got) == 8 and all(r["status"] == "pass" for r in got.values())
    retried = {rid: r for rid, r in got.items() if r["attempts"] > 1}
    assert lost_run in retried, (lost_run, sorted(retried))
    for rid, r in retried.items():
        assert rid not in before
        assert any(e.startswith("ray: ") for e in r["previous_errors"]), r["previous_errors"]
        assert r["timing"]["node"] == cluster.head_id  # flown again on the node that is left
        assert rid in stdout.split("retried after an error:", 1)[1].split("\n", 1)[0], stdout
    md = open(os.path.join(out, "report.md")).read()
    assert "retried after an error" in md and all(rid in md for rid in retried)
    print("retried:", {rid: r["previous_errors"] for rid, r in retried.items()})
    # the lost run's scratch, if no later run on this machine swept it yet, is anyone's to sweep: its owners are gone
    sweep_stale_scratch(cluster.scratch)
    assert not os.listdir(cluster.scratch)
    assert not c.scratch_left()
