"""Results store and report, from synthetic results (no flights)."""

from __future__ import annotations

import json
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from fcuemu.tools.campaign import report, spec
from fcuemu.tools.campaign.progress import Progress, fmt_duration
from fcuemu.tools.campaign.store import Store
from fcuemu.tools.scenario import load as load_scenario

FIXTURES = os.path.join(os.path.dirname(__file__), "fixtures")


def _campaign(tmp_path, runs=20):
    text = open(os.path.join(FIXTURES, "seeds-wind.toml")).read().replace("runs = 200", f"runs = {runs}")
    text = text.replace('scenario = "hover-short.toml"', f'scenario = "{os.path.join(FIXTURES, "hover-short.toml")}"')
    p = tmp_path / "c.toml"
    p.write_text(text)
    return str(p), spec.load(str(p))


def _result(rs, status, y_rmse, error=None):
    return {"run_id": rs.run_id, "index": rs.index, "status": status, "varied": rs.varied, "mode": "pil",
            "error": error, "code": "abc",
            "assertions": [{"name": "holds north within 1 m", "passed": status != "fail",
                            "message": "ok" if status != "fail" else "max |x - ref| = 1.2 > 1",
                            "values": {"max_abs_error": 1.2 if status == "fail" else 0.1}}] if status != "error" else [],
            "metrics": {"x_rmse_m": 0.1, "y_rmse_m": y_rmse, "alt_max_err_m": 0.05} if status != "error" else {},
            "refused_commands": [], "timing": {"process_s": 1.0}}


def test_store_writes_whole_files_and_resume_skips_only_finished_runs(tmp_path):
    st = Store(str(tmp_path))
    st.write({"run_id": "a", "status": "pass"}, b"npz-bytes")
    st.write({"run_id": "b", "status": "error"}, None)
    st.write({"run_id": "c", "status": "fail"}, None)
    (tmp_path / "d.json").write_text("{ half a fi")  # a torn file (not ours: ours are renamed into place)
    assert set(st.finished(["a", "b", "c", "d", "e"])) == {"a", "c"}
    assert (tmp_path / "a.npz").read_bytes() == b"npz-bytes"
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]
    st.write({"run_id": "a", "status": "pass"}, None)  # a rerun that keeps no steps drops the old file
    assert not (tmp_path / "a.npz").exists()
    st.discard(["a", "b"])
    assert set(st.existing(["a", "b", "c"])) == {"c"}


def test_wilson_interval():
    lo, hi = report.wilson(200, 200)
    assert hi == 1.0 and lo == pytest.approx(0.9812, abs=1e-3)
    lo, hi = report.wilson(50, 100)
    assert lo == pytest.approx(0.404, abs=1e-3) and hi == pytest.approx(0.596, abs=1e-3)


def test_distribution_percentiles_and_histogram():
    d = report.distribution(list(range(101)) + [None, math.nan])
    assert d["n"] == 101 and d["n_missing"] == 2
    assert d["p50"] == 50 and d["p95"] == 95 and d["min"] == 0 and d["max"] == 100
    assert sum(d["histogram"]["counts"]) == 101 and len(d["histogram"]["edges"]) == 21
    flat = report.distribution([3.0, 3.0])
    assert sum(flat["histogram"]["counts"]) == 2


def test_report_ranks_errors_then_failures_then_the_worst_metric(tmp_path):
    path, c = _campaign(tmp_path)
    runs = c.expand()
    results = {}
    for rs in runs:
        results[rs.run_id] = _result(rs, "pass", 0.01 * rs.index)
    results[runs[3].run_id] = _result(runs[3], "fail", 0.5)
    results[runs[7].run_id] = _result(runs[7], "error", None, error="run process killed by SIGKILL")
    del results[runs[9].run_id]  # not run
    out = str(tmp_path / "out")
    os.makedirs(out)
    rep = report.build(c, runs, results, out=out, campaign_file=path, mil_flag=False,
                       throughput={"engine": "local", "jobs": 2, "runs": 19, "wall_s": 10.0, "runs_per_min": 114.0,
                                   "run_s_mean": 1.0, "overhead_s_per_run": 0.05, "startup_s": 0.5})
    assert rep["counts"] == {"pass": 17, "fail": 1, "error": 1, "missing": 1}
    assert rep["pass_rate"] == pytest.approx(17 / 19)
    worst = [w["run_id"] for w in rep["worst"]]
    assert worst[:3] == [runs[7].run_id, runs[3].run_id, runs[19].run_id]  # error, fail, highest y_rmse_m (worst_by: the first metric)
    assert rep["metrics"]["y_rmse_m"]["n"] == 18
    assert rep["assertions"]["holds north within 1 m"] == {"pass": 17, "fail": 1}
    paths = report.write_all(rep, results, runs, out)
    md = open(paths["md"]).read()
    assert "| y_rmse_m | 18 |" in md and "pass rate: **89.5 %**" in md and "--only " + runs[7].run_id in md
    assert os.path.getsize(paths["png"]) > 10_000
    suite = ET.parse(paths["junit"]).getroot().find("testsuite")
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors"), suite.get("skipped")) == ("20", "1", "1", "1")
    assert len(suite.findall("testcase")) == 20
    assert json.load(open(paths["json"]))["counts"]["pass"] == 17


def test_the_repro_scenario_is_the_run_exactly(tmp_path):
    path, c = _campaign(tmp_path, runs=4)
    runs = c.expand()
    results = {rs.run_id: _result(rs, "pass", 0.1) for rs in runs}
    out = str(tmp_path / "out")
    os.makedirs(out)
    rep = report.build(c, runs, results, out=out, campaign_file=path, mil_flag=True)
    w = rep["worst"][0]
    assert w["repro"][0].endswith(f"--only {w['run_id']} --mil")
    scenario_file = w["repro"][1].split("--scenario ")[1].split()[0]
    sc = load_scenario(scenario_file)
    rs = next(r for r in runs if r.run_id == w["run_id"])
    want = rs.spec["scenario"]
    assert sc.seed == want["seed"]
    assert list(sc.wind_ned_m_s) == want["wind_ned_m_s"]  # bit for bit: floats written with repr
    assert [a.name for a in sc.assertions] == [a["name"] for a in want["assert"]]  # incl. the campaign's extra


def test_the_short_sitl_line_appears_only_when_sitl_options_express_the_run(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text(f'scenario = "{os.path.join(FIXTURES, "hover-short.toml")}"\n'
                 '[vary]\nseed = [3, 4]\nparams.MPC_XY_P = {{ values = [0.9, 1.1], zip = "g" }}\n'.replace("{{", "{")
                 .replace("}}", "}"))
    c = spec.load(str(p))
    runs = c.expand()
    rep = report.build(c, runs, {rs.run_id: _result(rs, "pass", 0.1) for rs in runs}, out=str(tmp_path),
                       campaign_file=str(p), mil_flag=False)
    line = rep["worst"][0]["repro"][2]
    assert "--seed " in line and "--set MPC_XY_P=" in line and "hover-short.toml" in line


def test_progress_line_counts_and_eta():
    class Sink:
        def __init__(self):
            self.text = ""

        def write(self, s):
            self.text += s

        def flush(self):
            pass

    sink = Sink()
    p = Progress(10, already={"pass": 2}, stream=sink)
    p.add("pass")
    p.add("fail")
    line = p.line()
    assert "4/10" in line and "pass 3" in line and "fail 1" in line and "left" in line
    assert np.isfinite(p.eta_s())
    p.close()
    assert fmt_duration(3725) == "1:02:05" and fmt_duration(float("nan")) == "--:--"
