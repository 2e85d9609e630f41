"""PIL reports: report.json (machine-readable), report.md (for people), PNG plots, JUnit XML."""

from __future__ import annotations

import json
import math
import os
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from ..scenario.assertions import quat_to_euler


def result_dict(sc, comparison, speed_check, assertions, profile, commands, timings, link, speeds) -> dict:
    return {
        "format": "fcuemu-pil-report-1",
        "scenario": sc.name, "description": sc.description, "airframe": sc.airframe,
        "controller": sc.controller, "seed": sc.seed, "duration_s": sc.duration_s, "link": link,
        "speeds": speeds,
        "passed": bool(comparison.passed and speed_check["identical"] and all(a.passed for a in assertions)
                       and all(r == 0 for _, _, r in commands)),
        "comparison": {
            "passed": comparison.passed, "samples": comparison.samples,
            "length_mismatch": comparison.length_mismatch, "groups": comparison.groups(),
            "signals": [vars(s) for s in comparison.signals],
            "first_divergence": [f"{s.group}.{s.signal}" for s in comparison.failures()[:5]],
        },
        "speed_invariance": speed_check,
        "assertions": [{"name": a.name, "passed": a.passed, "message": a.message, "values": a.values}
                       for a in assertions],
        "commands": [{"t_s": t, "action": a, "result": r} for t, a, r in commands],
        "profile": profile,
        "timings_s": timings,
    }


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def markdown(r: dict) -> str:
    c = r["comparison"]
    lines = [f"# PIL report: {r['scenario']} — {'PASS' if r['passed'] else 'FAIL'}", "",
             f"{r['description']}", "",
             f"airframe `{r['airframe']}`, controller `{r['controller']}`, seed {r['seed']}, "
             f"{r['duration_s']:g} s of vehicle time, link {r['link']}, PIL speeds {r['speeds']}", "",
             "## MIL against PIL, per signal group", "",
             "| group | result | max abs error | signals |", "|---|---|---|---|"]
    for g, v in c["groups"].items():
        lines.append(f"| {g} | {'pass' if v['passed'] else 'FAIL'} | {v['max_abs_error']:.3g} | "
                     f"{', '.join(v['signals'])} |")
    if c["length_mismatch"]:
        lines += ["", f"**Length mismatch:** {c['length_mismatch']}"]
    bad = [s for s in c["signals"] if not s["passed"]]
    if bad:
        lines += ["", "### Out of tolerance (earliest first)", "",
                  "| signal | first out of tolerance (s) | max abs error | RMS | tolerance (abs / rel) |",
                  "|---|---|---|---|---|"]
        for s in sorted(bad, key=lambda s: s["first_out_s"]):
            lines.append(f"| {s['group']}.{s['signal']} | {s['first_out_s']:.3f} | {s['max_abs_error']:.3g} | "
                         f"{s['rms_error']:.3g} | {s['tol_abs']:g} / {s['tol_rel']:g} |")
    sp = r["speed_invariance"]
    lines += ["", "## Speed invariance", "",
              f"PIL at speeds {sp['speeds']}: {'identical' if sp['identical'] else 'DIFFERENT: ' + ', '.join(sp['differing'])}"]
    lines += ["", "## Assertions on the flight", "", "| assertion | result | values |", "|---|---|---|"]
    for a in r["assertions"]:
        vals = ", ".join(f"{k} {v:.3g}" for k, v in a["values"].items())
        lines.append(f"| {a['name']} | {'pass' if a['passed'] else 'FAIL: ' + a['message']} | {vals} |")
    refused = [x for x in r["commands"] if x["result"] != 0]
    if refused:
        lines += ["", "Refused inputs: " + ", ".join(f"{x['action']} at {x['t_s']:.2f} s (MAV_RESULT {x['result']})"
                                                      for x in refused)]
    prof = r["profile"]
    if prof:
        lines += ["", "## fcu execution profile (PIL run)", "",
                  "| task | rate Hz | runs | min us | mean us | p99 us | max us | budget us | overruns | period share % |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for name, t in prof.items():
            lines.append(f"| {name} | {t['rate_hz']:g} | {t['runs']} | {t['min_us']} | {t['mean_us']} | {t['p99_us']} | "
                         f"{t['max_us']} | {t['budget_us']} | {t['overruns']} | {t['period_share_pct']} |")
        total = sum(t["period_share_pct"] for t in prof.values())
        lines += ["", f"All tasks together use {total:.1f} % of the 4 ms control period on average."]
    tm = r["timings_s"]
    lines += ["", "## Wall time", "", ", ".join(f"{k} {v:.2f} s" for k, v in tm.items()), ""]
    return "\n".join(lines)


def plots(directory: str, mil, pil, name: str) -> list[str]:
    """Overlay MIL and PIL (and the reference) per signal group, and the error over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = min(len(mil.sim["t_us"]), len(pil.sim["t_us"]))
    t = mil.sim["t_us"][:n] / 1e6
    files = []

    def euler(run):
        s = run.sim
        return quat_to_euler(s["qw"][:n], s["qx"][:n], s["qy"][:n], s["qz"][:n])

    fig, axes = plt.subplots(3, 2, figsize=(12, 9), sharex=True)
    for i, (c, label) in enumerate((("x", "X north (m)"), ("y", "Y east (m)"), ("z", "Z down (m)"))):
        ax = axes[i][0]
        ax.plot(t, mil.sim[c][:n], label="MIL", lw=2.2, alpha=0.6)
        ax.plot(t, pil.sim[c][:n], "--", label="PIL", lw=1.2)
        ref = mil.ref.get(f"ref_{c}")
        if ref is not None and not np.isnan(ref[:n]).all():
            ax.plot(t, ref[:n], ":", color="k", label="reference", lw=1)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    em, ep = euler(mil), euler(pil)
    for i, label in enumerate(("roll (deg)", "pitch (deg)", "yaw (deg)")):
        ax = axes[i][1]
        ax.plot(t, np.degrees(em[i]), label="MIL", lw=2.2, alpha=0.6)
        ax.plot(t, np.degrees(ep[i]), "--", label="PIL", lw=1.2)
        if i == 2:
            ref = mil.ref.get("ref_yaw")
            if ref is not None and not np.isnan(ref[:n]).all():
                ax.plot(t, np.degrees(ref[:n]), ":", color="k", label="reference", lw=1)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0][0].legend(loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("vehicle time (s)")
    fig.suptitle(f"{name}: MIL vs PIL")
    fig.tight_layout()
    path = os.path.join(directory, "position_attitude.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    files.append(path)

    from .compare import GROUPS

    fig, ax = plt.subplots(figsize=(12, 5))
    for group, (source, cols, tol_abs, _, unit) in GROUPS.items():
        a, b = getattr(mil, source), getattr(pil, source)
        err = np.zeros(n)
        for c in cols:
            d = np.abs(np.nan_to_num(b[c][:n]) - np.nan_to_num(a[c][:n]))
            err = np.maximum(err, d)
        ax.semilogy(t, np.maximum(err, 1e-12), label=f"{group} {unit}", lw=1)
    ax.set_xlabel("vehicle time (s)")
    ax.set_ylabel("max |PIL - MIL| in group (1e-12 = identical)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper left", ncol=3, fontsize=8)
    ax.set_title(f"{name}: PIL - MIL error over time")
    fig.tight_layout()
    path = os.path.join(directory, "error.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    files.append(path)

    from ..view.flight import Flight
    from ..view.logdir import add_steplogs
    from ..view.snapshot import render

    path = os.path.join(directory, "flight.png")  # the PIL flight at its end, as `fcuemu view --snapshot` draws it
    render(add_steplogs(Flight(), pil.sim, pil.fcu, f"{name}: PIL"), path)
    files.append(path)
    return files


def write(directory: str, report: dict, mil=None, pil=None) -> None:
    os.makedirs(directory, exist_ok=True)
    if mil is not None and pil is not None:
        report["plots"] = [os.path.basename(p) for p in plots(directory, mil, pil, report["scenario"])]
    with open(os.path.join(directory, "report.json"), "w", encoding="utf-8") as f:
        json.dump(report, f, indent=1, default=_json_default)
    with open(os.path.join(directory, "report.md"), "w", encoding="utf-8") as f:
        f.write(markdown(report))
        for p in report.get("plots", []):
            f.write(f"\n![{p}]({p})\n")


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, float) and math.isinf(o):
        return None
    raise TypeError(type(o).__name__)


def junit(path: str, reports: list[dict]) -> None:
    """One test case per scenario comparison, speed check and assertion."""
    cases = []
    for r in reports:
        sc = r["scenario"]
        c = r["comparison"]
        if c["passed"]:
            cases.append((sc, "mil_vs_pil", None))
        else:
            why = c["length_mismatch"] or "out of tolerance: " + ", ".join(c["first_divergence"])
            cases.append((sc, "mil_vs_pil", why))
        sp = r["speed_invariance"]
        cases.append((sc, "speed_invariance", None if sp["identical"] else "differs: " + ", ".join(sp["differing"])))
        for a in r["assertions"]:
            cases.append((sc, f"assert: {a['name']}", None if a["passed"] else a["message"]))
        for cmd in r["commands"]:
            if cmd["result"] != 0:
                cases.append((sc, f"input {cmd['action']} at {cmd['t_s']:.2f} s", f"refused (MAV_RESULT {cmd['result']})"))
    failures = sum(1 for _, _, f in cases if f)
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<testsuites name="fcuemu-pil" tests="{len(cases)}" failures="{failures}">',
           f'<testsuite name="fcuemu-pil" tests="{len(cases)}" failures="{failures}">']
    for sc, name, failure in cases:
        out.append(f"<testcase classname={quoteattr('pil.' + sc)} name={quoteattr(name)}>")
        if failure:
            out.append(f"<failure message={quoteattr(failure)}>{escape(failure)}</failure>")
        out.append("</testcase>")
    out += ["</testsuite>", "</testsuites>", ""]
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(out))


def write_index(directory: str, reports: list[dict]) -> None:
    """A summary of many scenarios: index.md and summary.json."""
    os.makedirs(directory, exist_ok=True)
    rows = ["# PIL summary", "", "| scenario | result | MIL vs PIL max abs error | assertions | speeds |",
            "|---|---|---|---|---|"]
    for r in reports:
        worst = max((g["max_abs_error"] for g in r["comparison"]["groups"].values()), default=0.0)
        asserts = f"{sum(a['passed'] for a in r['assertions'])}/{len(r['assertions'])}"
        rows.append(f"| [{r['scenario']}]({r['scenario']}/report.md) | {'pass' if r['passed'] else 'FAIL'} | "
                    f"{worst:.3g} | {asserts} | {'identical' if r['speed_invariance']['identical'] else 'differ'} |")
    with open(os.path.join(directory, "index.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(rows) + "\n")
    with open(os.path.join(directory, "summary.json"), "w", encoding="utf-8") as f:
        json.dump([{"scenario": r["scenario"], "passed": r["passed"]} for r in reports], f, indent=1)
