"""The campaign report: report.md, report.json, report.png and junit.xml in the results directory.

Pass rate (with a 95 % Wilson interval: 200 passes out of 200 still only bound the failure rate
below 1.9 %), pass counts per assertion, the distribution of every metric (percentiles and a
histogram), a table per grid point when something is swept, and the worst runs, each with the
commands that fly it again alone.
"""

from __future__ import annotations

import json
import math
import os
import shlex
import xml.etree.ElementTree as ET

import numpy as np

from . import toml_out
from .runproc import materialize
from .store import write_json

PERCENTILES = (1, 5, 25, 50, 75, 95, 99)
SPARK = " ▁▂▃▄▅▆▇█"


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def distribution(values, bins: int = 20) -> dict:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    out = {"n": int(v.size), "n_missing": int(len(values) - v.size)}
    if v.size == 0:
        return out
    out.update(mean=float(v.mean()), std=float(v.std()), min=float(v.min()), max=float(v.max()))
    out.update({f"p{p}": float(np.percentile(v, p)) for p in PERCENTILES})
    lo, hi = float(v.min()), float(v.max())
    if hi == lo:
        lo, hi = lo - 0.5 * max(abs(lo), 1e-12), hi + 0.5 * max(abs(hi), 1e-12)
    counts, edges = np.histogram(v, bins=bins, range=(lo, hi))
    out["histogram"] = {"edges": [float(e) for e in edges], "counts": [int(c) for c in counts]}
    return out


def sparkline(counts) -> str:
    top = max(counts) if counts else 0
    if not top:
        return ""
    return "".join(SPARK[0 if c == 0 else max(1, int(round(c / top * (len(SPARK) - 1))))] for c in counts)


def _g(x) -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.4g}"


def _short(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(_short(x) for x in v) + "]"
    return str(v)


def describe_varied(varied: dict) -> str:
    return " ".join(f"{k}={_short(v)}" for k, v in varied.items())


# -- building ------------------------------------------------------------------------------------
def build(campaign, runs, results: dict, *, out: str, campaign_file: str, mil_flag: bool,
          throughput: dict | None = None) -> dict:
    """The report as a dict (report.json). `runs`: the campaign's RunSpecs; `results`: id -> result."""
    n = len(runs)
    status = {rs.run_id: (results.get(rs.run_id) or {}).get("status", "missing") for rs in runs}
    counts = {k: sum(1 for s in status.values() if s == k) for k in ("pass", "fail", "error", "missing")}
    decided = counts["pass"] + counts["fail"] + counts["error"]
    lo, hi = wilson(counts["pass"], decided)
    per_assert: dict = {}
    assert_values: dict = {}
    for rs in runs:
        r = results.get(rs.run_id)
        if not r:
            continue
        for a in r.get("assertions", []):
            d = per_assert.setdefault(a["name"], {"pass": 0, "fail": 0})
            d["pass" if a["passed"] else "fail"] += 1
            for k, v in a.get("values", {}).items():
                assert_values.setdefault(f"{a['name']} [{k}]", []).append(v)
        if r.get("refused_commands"):
            d = per_assert.setdefault("every command accepted", {"pass": 0, "fail": 0})
            d["fail"] += 1
        elif r.get("status") in ("pass", "fail"):
            per_assert.setdefault("every command accepted", {"pass": 0, "fail": 0})["pass"] += 1
    metric_names = [m["name"] for m in campaign.metrics]
    metrics = {name: distribution([(results.get(rs.run_id) or {}).get("metrics", {}).get(name)
                                   for rs in runs if rs.run_id in results]) for name in metric_names}
    grid = _by_grid_point(campaign, runs, results, metric_names) if len(campaign.grid) > 1 else []
    worst = _worst(campaign, runs, results, out=out, campaign_file=campaign_file, mil_flag=mil_flag)
    codes = sorted({r.get("code") for r in results.values() if r.get("code")})
    disturbed = sorted(rid for rid, r in results.items() if any((r.get("lockstep") or {}).values()))
    retried = [{"run_id": rid, "status": r.get("status"), "attempts": r.get("attempts", 1),
                "previous_errors": r.get("previous_errors", [])}
               for rid, r in sorted(results.items()) if r.get("attempts", 1) > 1]
    timing = [r.get("timing", {}) for r in results.values()]
    return {
        "campaign": campaign.name, "description": campaign.description, "file": campaign_file,
        "scenario": campaign.scenario_path, "mode": campaign.mode, "runs": n, "counts": counts,
        "pass_rate": counts["pass"] / decided if decided else math.nan, "pass_rate_95": [lo, hi],
        "assertions": per_assert, "metrics": metrics,
        "assertion_values": {k: distribution(v) for k, v in assert_values.items()},
        "grid": grid, "worst_by": campaign.worst_by, "worst": worst, "code_versions": codes,
        "lockstep_disturbed": disturbed, "retried": retried,
        "run_time_s": distribution([t.get("process_s") for t in timing if t.get("process_s") is not None]),
        "throughput": throughput or {},
        "varies": [{"path": a.path, "kind": a.kind, "what": a.describe()} for a in campaign.axes],
    }


def _by_grid_point(campaign, runs, results, metric_names) -> list:
    rows = []
    for g, point in enumerate(campaign.grid):
        rs_g = [rs for rs in runs if rs.grid_point == g]
        res = [results[rs.run_id] for rs in rs_g if rs.run_id in results]
        passed = sum(1 for r in res if r.get("status") == "pass")
        row = {"point": point, "runs": len(rs_g), "pass": passed, "done": len(res),
               "medians": {}}
        for name in metric_names:
            v = [r.get("metrics", {}).get(name) for r in res]
            v = [x for x in v if x is not None and math.isfinite(x)]
            row["medians"][name] = float(np.median(v)) if v else None
        rows.append(row)
    return rows


def _rank_key(campaign, r: dict):
    order = {"error": 0, "fail": 1, "pass": 2}.get(r.get("status"), 3)
    by = campaign.worst_by
    if not by:
        return (order, 0.0)
    name, sign = (by[1:], 1.0) if by.startswith("-") else (by, -1.0)
    v = r.get("metrics", {}).get(name)
    v = v if v is not None and math.isfinite(v) else math.inf * -sign
    return (order, sign * v)


def _worst(campaign, runs, results, *, out, campaign_file, mil_flag) -> list:
    by_id = {rs.run_id: rs for rs in runs}
    ranked = sorted((r for r in results.values() if r.get("run_id") in by_id), key=lambda r: _rank_key(campaign, r))
    rows = []
    repro_dir = os.path.join(out, "repro")
    for r in ranked[:campaign.worst]:
        rs = by_id[r["run_id"]]
        cmds = [_join(["fcuemu", "campaign", campaign_file, "--only", rs.run_id] + (["--mil"] if mil_flag else []))]
        os.makedirs(repro_dir, exist_ok=True)
        raw = materialize(rs.spec, repro_dir)
        if rs.spec.get("airframe"):  # one airframe file per run: the name says which
            path = raw["airframe"]
            new = os.path.join(repro_dir, f"{rs.run_id}.airframe.toml")
            os.replace(path, new)
            raw["airframe"] = new
        raw["name"] = f"{raw.get('name', 'scenario')}-{rs.run_id}"
        scenario_file = os.path.join(repro_dir, f"{rs.run_id}.toml")
        with open(scenario_file, "w", encoding="utf-8") as f:
            f.write(f"# {campaign.name} run {rs.run_id}: {describe_varied(rs.varied)}\n")
            f.write(f"# fly it alone: fcuemu sitl --scenario {scenario_file} --speed 0 --instance auto\n")
            f.write(toml_out.dumps(raw))
        cmds.append(_join(["fcuemu", "sitl", "--scenario", scenario_file, "--speed", "0", "--instance", "auto"]))
        short = _sitl_line(campaign, rs)
        if short:
            cmds.append(short)
        failures = [a["name"] + ": " + a["message"] for a in r.get("assertions", []) if not a["passed"]]
        failures += [f"t={c['t_s']:.2f} s {c['action']} refused (MAV_RESULT {c['result']})"
                     for c in r.get("refused_commands", [])]
        if r.get("status") == "error":
            failures.append(r.get("error") or "error")
        rows.append({"run_id": rs.run_id, "status": r.get("status"), "varied": rs.varied,
                     "metrics": r.get("metrics", {}), "failures": failures, "repro": cmds,
                     "attempts": r.get("attempts", 1)})
    return rows


def _sitl_line(campaign, rs) -> str | None:
    """A `fcuemu sitl --scenario BASE --seed ... --set ...` line, when the run's changes fit those options."""
    sc = rs.spec["scenario"]
    base_params = campaign.base.get("params", {})
    changed = {**campaign.overrides, **rs.varied}
    argv = ["fcuemu", "sitl", "--scenario", campaign.scenario_path, "--speed", "0", "--instance", "auto"]
    for path, v in changed.items():
        if path == "seed":
            argv += ["--seed", str(int(v))]
        elif path == "airframe" and isinstance(v, str) and not rs.spec.get("airframe"):
            argv += ["--airframe", v]
        elif path.startswith("params.") and path[7:] not in base_params:
            argv += ["--set", f"{path[7:]}={_param_text(v)}"]
        else:
            return None
    if rs.spec.get("firmware_params") or rs.spec.get("airframe"):
        return None
    return _join(argv) if sc else None


def _param_text(v) -> str:
    return str(int(v)) if isinstance(v, (bool, int)) else repr(float(v))


def _join(argv) -> str:
    return " ".join(shlex.quote(str(a)) for a in argv)


# -- writing -------------------------------------------------------------------------------------
def write_all(report: dict, results: dict, runs, out: str) -> dict:
    paths = {"json": os.path.join(out, "report.json"), "md": os.path.join(out, "report.md"),
             "png": os.path.join(out, "report.png"), "junit": os.path.join(out, "junit.xml")}
    write_json(paths["json"], report)
    with open(paths["md"] + ".tmp", "w", encoding="utf-8") as f:
        f.write(markdown(report))
    os.replace(paths["md"] + ".tmp", paths["md"])
    junit(report, results, runs, paths["junit"])
    try:
        plot(report, results, runs, paths["png"])
    except Exception as e:  # noqa: BLE001 - a missing plot must not lose the rest of the report
        paths["png"] = None
        report["plot_error"] = str(e)
    return paths


def markdown(rep: dict) -> str:
    c = rep["counts"]
    lo, hi = rep["pass_rate_95"]
    L = [f"# Campaign {rep['campaign']}", ""]
    if rep.get("description"):
        L += [rep["description"], ""]
    L += [f"- file: `{rep['file']}`; base scenario: `{rep['scenario']}`; mode: **{rep['mode'].upper()}**",
          f"- runs: {rep['runs']} — **pass {c['pass']}**, fail {c['fail']}, error {c['error']}"
          + (f", not run {c['missing']}" if c["missing"] else ""),
          f"- pass rate: **{_pct(rep['pass_rate'])}** (95 % interval {_pct(lo)} – {_pct(hi)})"]
    if rep.get("varies"):
        L.append("- varies: " + "; ".join(f"`{v['path']}` {v['what']}" for v in rep["varies"]))
    if rep.get("lockstep_disturbed"):
        n = len(rep["lockstep_disturbed"])
        L.append(f"- lockstep re-sent steps in {n} run{'s' if n > 1 else ''} (the fcu did not answer a step within "
                 f"100 ms: a loaded machine; a re-sent step is idempotent, the flight is the same): "
                 + ", ".join(f"`{r}`" for r in rep["lockstep_disturbed"][:10]) + (" ..." if n > 10 else ""))
    if rep.get("retried"):
        L.append(f"- retried after an error: {retried_text(rep['retried'])}")
    if len(rep.get("code_versions", [])) > 1:
        L.append(f"- **mixed code versions**: {', '.join(rep['code_versions'])} (results from different code)")
    t = rep.get("throughput") or {}
    if t.get("runs"):
        L.append(f"- this invocation: {t['runs']} runs in {t['wall_s']:.1f} s on {t['engine']} x{t['jobs']}: "
                 f"{t['runs_per_min']:.1f} runs/min, {t['run_s_mean']:.2f} s per run process, "
                 f"{t['overhead_s_per_run']:.3f} s engine overhead per run")
    L += ["", "## Assertions", "", "| assertion | pass | fail |", "| --- | ---: | ---: |"]
    for name, d in rep["assertions"].items():
        L.append(f"| {name} | {d['pass']} | {d['fail']} |")
    if rep["metrics"]:
        L += ["", "## Metrics", "", _dist_header()]
        for name, d in rep["metrics"].items():
            L.append(_dist_row(name, d))
    if rep.get("assertion_values"):
        L += ["", "## Values the assertions measured", "", _dist_header()]
        for name, d in rep["assertion_values"].items():
            L.append(_dist_row(name, d))
    if rep.get("grid"):
        names = list(rep["metrics"])
        L += ["", "## Per grid point", "",
              "| point | runs | pass | " + " | ".join(f"median {n}" for n in names) + " |",
              "| --- | ---: | ---: | " + " | ".join("---:" for _ in names) + " |"]
        for row in rep["grid"]:
            L.append(f"| {describe_varied(row['point'])} | {row['done']}/{row['runs']} | {row['pass']} | "
                     + " | ".join(_g(row["medians"].get(n)) for n in names) + " |")
    if rep.get("worst"):
        by = rep.get("worst_by") or ""
        order = (f"then by {'lowest' if by.startswith('-') else 'highest'} `{by.lstrip('-')}`" if by
                 else "then in run order")
        L += ["", f"## Worst runs (errors and failures first, {order})", ""]
        for w in rep["worst"]:
            m = ", ".join(f"{k} {_g(v)}" for k, v in w["metrics"].items())
            L += [f"### {w['run_id']} — {w['status'].upper()}", "",
                  f"- varied: `{describe_varied(w['varied'])}`" if w["varied"] else "- varied: nothing", ]
            if m:
                L.append(f"- metrics: {m}")
            if w.get("attempts", 1) > 1:
                L.append(f"- attempts: {w['attempts']}")
            for fmsg in w["failures"]:
                L.append(f"- {fmsg}")
            L += ["", "```sh"] + w["repro"] + ["```", ""]
    L += ["", "The first command reruns the run through the campaign (same metrics); the second flies the run's "
          "resolved scenario alone on the processes (with the campaign's extra assertions); a third, when the "
          "run's changes fit `sitl`'s options, flies the base scenario with them (the base scenario's "
          "assertions only).", ""]
    return "\n".join(L)


def retried_text(retried: list, limit: int = 10) -> str:
    """'2 runs: `ID` (2 attempts, pass; before: ray: NodeDiedError ...), ...'."""
    n = len(retried)
    items = [f"`{r['run_id']}` ({r['attempts']} attempts, {r['status']}; before: "
             f"{'; '.join(str(e)[:120] for e in r['previous_errors']) or '?'})" for r in retried[:limit]]
    return f"{n} run{'s' if n > 1 else ''}: " + ", ".join(items) + (" ..." if n > limit else "")


def _pct(x) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{100 * x:.1f} %"


def _dist_header() -> str:
    cols = ["n", "mean", "std", "min"] + [f"p{p}" for p in PERCENTILES] + ["max", "histogram"]
    return "| name | " + " | ".join(cols) + " |\n| --- | " + " | ".join("---:" for _ in cols[:-1]) + " | --- |"


def _dist_row(name, d) -> str:
    if not d.get("n"):
        return f"| {name} | 0 | " + " | ".join("—" for _ in range(len(PERCENTILES) + 4)) + " | |"
    vals = [str(d["n"]), _g(d["mean"]), _g(d["std"]), _g(d["min"])] + [_g(d[f"p{p}"]) for p in PERCENTILES] + \
        [_g(d["max"])]
    return f"| {name} | " + " | ".join(vals) + f" | `{sparkline(d['histogram']['counts'])}` |"


def junit(rep: dict, results: dict, runs, path: str) -> None:
    c = rep["counts"]
    suite = ET.Element("testsuite", name=f"campaign.{rep['campaign']}", tests=str(rep["runs"]),
                       failures=str(c["fail"]), errors=str(c["error"]), skipped=str(c["missing"]),
                       time=f"{sum((r.get('timing') or {}).get('process_s', 0.0) for r in results.values()):.3f}")
    for rs in runs:
        r = results.get(rs.run_id)
        name = f"{rs.run_id} {describe_varied(rs.varied)}".strip()
        case = ET.SubElement(suite, "testcase", classname=f"campaign.{rep['campaign']}", name=name,
                             time=f"{((r or {}).get('timing') or {}).get('process_s', 0.0):.3f}")
        if r is None:
            ET.SubElement(case, "skipped", message="not run")
            continue
        if r["status"] == "fail":
            msgs = [f"{a['name']}: {a['message']}" for a in r.get("assertions", []) if not a["passed"]]
            msgs += [f"{x['action']} refused (MAV_RESULT {x['result']})" for x in r.get("refused_commands", [])]
            el = ET.SubElement(case, "failure", message="; ".join(msgs)[:500])
            el.text = "\n".join(msgs)
        elif r["status"] == "error":
            el = ET.SubElement(case, "error", message=(r.get("error") or "error")[:500])
            el.text = (r.get("traceback") or "") + (r.get("log_tail") or "")
        props = ET.SubElement(case, "properties")
        for k, v in (r.get("metrics") or {}).items():
            ET.SubElement(props, "property", name=k, value=_g(v))
    tree = ET.ElementTree(ET.Element("testsuites"))
    tree.getroot().append(suite)
    ET.indent(tree)
    tree.write(path + ".tmp", encoding="utf-8", xml_declaration=True)
    os.replace(path + ".tmp", path)


def plot(rep: dict, results: dict, runs, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(rep["metrics"]) or list(rep.get("assertion_values", {}))[:6]
    source = "metrics" if rep["metrics"] else "assertion_values"
    n = max(1, len(names))
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 3.4 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, names):
        d = rep[source][name]
        if not d.get("n"):
            ax.set_title(f"{name}: no values")
            continue
        edges = d["histogram"]["edges"]
        by_status = {"pass": [], "fail": [], "error": []}
        for rs in runs:
            r = results.get(rs.run_id)
            if not r:
                continue
            if source == "metrics":
                v = r.get("metrics", {}).get(name)
            else:
                v = _assert_value(r, name)
            if v is not None and math.isfinite(v):
                by_status.setdefault(r["status"], []).append(v)
        ax.hist([by_status["pass"], by_status["fail"] + by_status["error"]], bins=edges, stacked=True,
                color=["#4c9a5f", "#c0392b"], label=["pass", "fail/error"])
        for p, style in ((50, "-"), (95, "--")):
            ax.axvline(d[f"p{p}"], color="k", linestyle=style, linewidth=0.8, label=f"p{p} {d[f'p{p}']:.3g}")
        ax.set_title(name, fontsize=9)
        ax.set_ylabel("runs")
        ax.legend(fontsize=7)
    c = rep["counts"]
    fig.suptitle(f"{rep['campaign']} ({rep['mode'].upper()}): pass {c['pass']}/{rep['runs']} "
                 f"({_pct(rep['pass_rate'])}), fail {c['fail']}, error {c['error']}", fontsize=11)
    fig.tight_layout()
    fig.savefig(path + ".tmp.png", dpi=90)
    plt.close(fig)
    os.replace(path + ".tmp.png", path)


def _assert_value(r: dict, label: str):
    for a in r.get("assertions", []):
        for k, v in a.get("values", {}).items():
            if f"{a['name']} [{k}]" == label:
                return v
    return None


def load_json(path: str) -> dict:
    with open(path, encoding="utf-8") as f:
        return json.load(f)
