"""Run attempts in their own processes: results, timeouts, retries, cancel, a dying run server."""

from __future__ import annotations

import io
import os
import signal
import tempfile
import time

import numpy as np
import pytest

from fcuemu.tools.campaign import engines, execute, spec

FIXTURES = os.path.join(os.path.dirname(__file__), "fixtures")


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    d = tmp_path_factory.mktemp("c")
    text = open(os.path.join(FIXTURES, "seeds-wind.toml")).read().replace("runs = 200", "runs = 6")
    text = text.replace('scenario = "hover-short.toml"', f'scenario = "{os.path.join(FIXTURES, "hover-short.toml")}"')
    (d / "c.toml").write_text(text)
    return spec.load(str(d / "c.toml"))


@pytest.fixture(autouse=True)
def _server(tmp_path, monkeypatch):
    # Our own temp dir: other tests (other workers) make run scratch directories with the same run ids.
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    yield
    execute.shutdown()


def _leftovers(pid: int) -> list:
    """What a run left, found as the engine finds it (signal 0: just find): the children it started
    (their environment names it) and those it forked (they stay in its session)."""
    return execute.sweep(pid, 0) + execute.kill_session(pid, 0)


def _scratch_dirs(run_id: str) -> list:
    return [p for p in os.listdir(tempfile.gettempdir()) if p.startswith(f"fcuemu-run-{run_id}-")]


def test_a_mil_run_returns_its_verdict_metrics_and_steps(campaign):
    rs = campaign.with_mode("mil").expand()[0]
    result, steps = execute.run_one(rs.spec)
    assert result["status"] == "pass", result
    assert result["run_id"] == rs.run_id and result["varied"] == rs.varied
    assert set(result["metrics"]) == {"x_rmse_m", "y_rmse_m", "alt_max_err_m"}
    assert all(np.isfinite(v) for v in result["metrics"].values())
    assert [a["passed"] for a in result["assertions"]] == [True] * 4
    data = np.load(io.BytesIO(steps))
    assert {"t", "x", "y", "alt", "est_x", "u1"} <= set(data.files)
    assert len(data["t"]) == 1750 and data["t"][-1] == pytest.approx(7.0)
    assert not _scratch_dirs(rs.run_id)


def test_a_run_over_its_wall_timeout_is_stopped_with_everything_it_started(campaign):
    rs = campaign.expand()[1]  # PIL, long enough to be flying when its 0.8 s are up
    long = {**rs.spec, "scenario": {**rs.spec["scenario"], "duration_s": 600.0}}
    h = execute.RunHandle(long, timeout_s=0.8).start()
    while not h.poll():
        time.sleep(0.02)
    result, steps = h.collect()
    assert result["status"] == "error" and result["error"].startswith("timeout"), result
    assert steps is None
    assert not _leftovers(h.pid)
    assert not _scratch_dirs(rs.run_id)


def test_an_erroring_run_is_retried_then_reported(campaign):
    rs = campaign.with_mode("mil").expand()[2]
    bad = {**rs.spec, "scenario": {**rs.spec["scenario"], "airframe": "no-such-airframe"}}
    got = []
    engines.LocalEngine(2, retries=2).run([bad], lambda r, s: got.append(r))
    (r,) = got
    assert r["status"] == "error" and "no-such-airframe" in r["error"]
    assert r["attempts"] == 3 and len(r["previous_errors"]) == 2


def test_a_cancel_stops_every_run_in_flight(campaign):
    specs = [rs.spec for rs in campaign.expand()]  # PIL
    got = []

    def on_result(result, steps):
        got.append(result)
        raise KeyboardInterrupt  # as a Ctrl-C while the next runs are flying

    e = engines.LocalEngine(2, retries=0)
    z = execute.zygote()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        e.run(specs, on_result)
    assert time.monotonic() - t0 < 30
    assert len(got) == 1
    time.sleep(0.1)
    assert z.proc.poll() is not None, "the run server outlived the cancel"
    for rs in campaign.expand():
        assert not _scratch_dirs(rs.run_id)
    assert not execute.sweep(os.getpid(), 0)


def test_a_dead_run_server_fails_its_runs_and_a_new_one_takes_over(campaign):
    specs = [rs.spec for rs in campaign.with_mode("mil").expand()[:4]]
    got = []
    e = engines.LocalEngine(2, retries=1)
    z = execute.zygote()
    killed = []

    def on_result(result, steps):
        got.append(result)
        if not killed:
            os.kill(z.pid, signal.SIGKILL)
            killed.append(z.pid)

    e.run(specs, on_result)
    assert sorted(r["index"] for r in got) == [0, 1, 2, 3]
    assert all(r["status"] == "pass" for r in got), [(r["status"], r.get("error")) for r in got]
    assert execute.zygote().pid != z.pid


def test_stale_scratch_directories_are_swept_and_live_ones_kept(tmp_path):
    root = str(tmp_path)
    me = execute._identity(os.getpid())

    def scratch(name, owners=None, age_s=0.0):
        d = tmp_path / f"{execute.SCRATCH_PREFIX}{name}"
        d.mkdir()
        (d / "run.log").write_text("x")
        if owners is not None:
            execute._write_owners(str(d), owners)
        t = time.time() - age_s
        os.utime(d, (t, t))
        return str(d)

    live = scratch("live", {"engine": me, "zygote": None})
    dead = scratch("dead", {"engine": [me[0], me[1] + 1], "zygote": None, "run": None})  # a reused pid
    fresh = scratch("fresh")  # no owners yet: being set up
    orphan = scratch("orphan", age_s=3600)
    removed = execute.sweep_stale_scratch(root)
    assert sorted(removed) == sorted([dead, orphan])
    assert os.path.isdir(live) and os.path.isdir(fresh)
