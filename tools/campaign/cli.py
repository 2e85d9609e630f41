"""`fcuemu campaign FILE.toml`: many lockstep runs of one scenario, across cores or a Ray cluster.

    fcuemu campaign FILE.toml [--engine local|ray] [--jobs N] [--out DIR] [--resume | --fresh] [--mil]
    fcuemu campaign FILE.toml --only RUN_ID [RUN_ID ...]     # fly some runs again, print their details
    fcuemu campaign FILE.toml --list                         # the runs the file expands to

Results go to DIR/<run_id>.json (+ .npz), the report to DIR/report.{md,json,png} and DIR/junit.xml.
Exit status: 0 every run passed, 1 some failed or errored, 2 a bad file or option, 130 cancelled.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time

from fcuemu.iolib import argtypes as at

from . import report as report_mod
from .spec import CampaignError, load
from .store import MANIFEST, Store, write_json


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE.toml", help="the campaign file")
    p.add_argument("--engine", choices=("local", "ray"), default="local",
                   help="local: processes on this machine (default); ray: Ray tasks (pip install 'fcuemu[cluster]')")
    p.add_argument("--jobs", "-j", type=at.int_range(1, 4096), default=None, help="runs at a time (default: the cores / the cluster's CPUs)")
    p.add_argument("--out", default=None, help="results directory (default runs/campaign-NAME[-mil])")
    p.add_argument("--resume", action="store_true", help="keep the finished runs in --out, run only the others")
    p.add_argument("--fresh", action="store_true", help="discard this campaign's results in --out first")
    p.add_argument("--mil", action="store_true", help="model-in-the-loop: in-process runs, no sim/fcu processes")
    p.add_argument("--only", nargs="+", default=None, metavar="RUN_ID", help="run just these (ids or indices)")
    p.add_argument("--list", action="store_true", help="print the runs and exit")
    p.add_argument("--address", type=_ray_address, default=None,
                   help="ray: the cluster (auto, HEAD:PORT or ray://HEAD[:PORT]; default $RAY_ADDRESS, else a local Ray)")
    p.add_argument("--timeout", type=at.positive, default=None, help="wall seconds per run attempt (overrides the file)")
    p.add_argument("--retries", type=at.int_range(0, 100), default=None, help="attempts after an error (overrides the file)")
    p.add_argument("--window", type=at.int_range(1, 100_000), default=None, help="ray: tasks in flight (default 2 x CPUs)")
    p.add_argument("--no-report", action="store_true", help="skip the report (results only)")


def _ray_address(text: str) -> str:
    from .ray_engine import check_address

    try:
        return check_address(text)
    except ValueError as e:
        raise at.ArgumentTypeError(str(e)) from None


def _stop_on_signal(signum, frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


def run(args) -> int:
    try:
        campaign = load(args.file)
    except CampaignError as e:
        print(f"fcuemu campaign: {e}", file=sys.stderr)
        return 2
    if args.address and args.engine != "ray":
        print("fcuemu campaign: argument --address: a Ray cluster's address, for --engine ray", file=sys.stderr)
        return 2
    address_from = "argument --address"
    if args.engine == "ray" and not args.address and os.environ.get("RAY_ADDRESS"):
        address_from = "RAY_ADDRESS"
        try:
            args.address = _ray_address(os.environ["RAY_ADDRESS"])
        except at.ArgumentTypeError as e:
            print(f"fcuemu campaign: {address_from}: {e}", file=sys.stderr)
            return 2
    if args.mil:
        campaign = campaign.with_mode("mil")
    runs = campaign.expand()
    if args.engine == "ray" and args.address and not args.list:
        from .ray_engine import probe_address

        try:  # before anything is written: an unreachable cluster is a bad option
            probe_address(args.address)
        except ConnectionError as e:
            print(f"fcuemu campaign: {address_from}: {e}", file=sys.stderr)
            return 2
    if args.list:
        for rs in runs:
            print(rs.run_id, report_mod.describe_varied(rs.varied))
        print(f"{len(runs)} runs ({campaign.mode}); grid {len(campaign.grid)} x samples {campaign.samples}")
        return 0
    selected = runs
    if args.only:
        by_key = {rs.run_id: rs for rs in runs} | {str(rs.index): rs for rs in runs}
        missing = [k for k in args.only if k not in by_key]
        if missing:
            print(f"fcuemu campaign: no run {', '.join(missing)} in {args.file} ({campaign.mode}; "
                  f"ids look like {runs[0].run_id}; --list shows them)", file=sys.stderr)
            return 2
        selected = [by_key[k] for k in args.only]
    out = args.out or os.path.join("runs", f"campaign-{campaign.name}" + ("-mil" if campaign.mode == "mil" else ""))
    from ..preflight import writable_dir

    writable_dir("--out", out)
    store = Store(out)
    ids = [rs.run_id for rs in runs]
    done: dict = {}
    if not args.only:
        existing = store.existing(ids)
        if args.fresh:
            store.discard(ids)
        elif existing and not args.resume:
            print(f"fcuemu campaign: {out} already holds {len(existing)} results of this campaign: --resume to keep "
                  f"them and run the rest, --fresh to start over, or another --out", file=sys.stderr)
            return 2
        elif args.resume:
            done = store.finished(ids)
    from .runproc import code_fingerprint

    other_code = sorted({r.get("code") for r in done.values()} - {code_fingerprint(), None})
    if other_code:
        n = sum(1 for r in done.values() if r.get("code") in other_code)
        print(f"fcuemu campaign: warning: {n} finished results in {out} were flown with other code "
              f"({', '.join(other_code)}; this is {code_fingerprint()}): the report mixes them; --fresh flies "
              f"everything with this code", file=sys.stderr)
    todo = [rs for rs in selected if rs.run_id not in done]
    for rs in todo:
        if args.timeout is not None:
            rs.spec["timeout_s"] = args.timeout
    retries = campaign.retries if args.retries is None else args.retries
    write_json(os.path.join(out, MANIFEST), {
        "campaign": campaign.name, "file": os.path.abspath(args.file), "mode": campaign.mode,
        "scenario": campaign.scenario_path, "runs": len(runs), "code": code_fingerprint(),
        "run_ids": ids})
    for s in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, _stop_on_signal)

    print(f"campaign {campaign.name}: {len(runs)} runs ({campaign.mode.upper()}, {campaign.scenario_path}); "
          f"{len(done)} already finished, {len(todo)} to run on {args.engine}; results in {out}", file=sys.stderr)
    results = dict(done)
    fresh: list = []

    def on_result(result, steps):
        store.write(result, steps)
        results[result["run_id"]] = result
        fresh.append(result)
        if args.only:
            _print_run(result)

    from .progress import Progress

    already = {}
    for r in done.values():
        already[r["status"]] = already.get(r["status"], 0) + 1
    progress = Progress(len(selected) if args.only else len(runs), already=already, label=f"{campaign.name} ")
    engine = None
    t0 = time.monotonic()
    try:
        from .engines import LocalEngine
        from .ray_engine import RayEngine

        if args.engine == "ray":
            engine = RayEngine(args.jobs, retries, address=args.address, window=args.window)
        else:
            engine = LocalEngine(args.jobs, retries)
        t_engine = time.monotonic()
        if todo:
            engine.run([rs.spec for rs in todo], on_result, None if args.only else progress)
        wall = time.monotonic() - t_engine
    except KeyboardInterrupt:
        progress.close()
        left = len(runs) - sum(1 for r in results.values() if r.get("status") in ("pass", "fail"))
        print(f"\nfcuemu campaign: cancelled; {len(fresh)} runs finished now, {left} left. Continue with:\n"
              f"  fcuemu campaign {args.file} --resume --out {out}" + (" --mil" if args.mil else ""), file=sys.stderr)
        return 130
    finally:
        if engine is not None:
            engine.close()
    if not args.only:
        progress.close()
    throughput = _throughput(fresh, wall, engine, t_engine - t0)
    if args.only:
        bad = [r for r in fresh if r["status"] != "pass"]
        return 1 if bad else 0
    status = 0 if all(results.get(i, {}).get("status") == "pass" for i in ids) else 1
    if args.no_report:
        return status
    rep = report_mod.build(campaign, runs, results, out=out, campaign_file=args.file, mil_flag=args.mil,
                           throughput=throughput)
    paths = report_mod.write_all(rep, results, runs, out)
    _print_summary(rep, paths, throughput)
    return status


def _throughput(fresh: list, wall: float, engine, startup_s: float) -> dict:
    n = len(fresh)
    if not n or wall <= 0:
        return {}
    proc = [r.get("timing", {}).get("process_s") for r in fresh]
    proc = [p for p in proc if p is not None]
    mean = sum(proc) / len(proc) if proc else float("nan")
    return {"engine": engine.name, "jobs": engine.jobs, "runs": n, "wall_s": wall, "startup_s": startup_s,
            "runs_per_min": n / wall * 60.0, "run_s_mean": mean,
            "overhead_s_per_run": (wall * engine.jobs - sum(proc)) / n if proc else float("nan")}


def _print_run(r: dict) -> None:
    print(f"{r['run_id']} {r['status'].upper()}  {report_mod.describe_varied(r.get('varied', {}))}")
    if r.get("error"):
        print(f"  error: {r['error']}")
        if r.get("log_tail"):
            print("  " + r["log_tail"].rstrip().replace("\n", "\n  "))
    for a in r.get("assertions", []):
        values = ", ".join(f"{k} {v:.4g}" for k, v in a["values"].items())
        print(f"  {'PASS' if a['passed'] else 'FAIL'}  {a['name']}: {values}"
              + ("" if a["passed"] else f" -- {a['message']}"))
    for c in r.get("refused_commands", []):
        print(f"  FAIL  t={c['t_s']:.2f} s {c['action']} refused (MAV_RESULT {c['result']})")
    for k, v in r.get("metrics", {}).items():
        print(f"  metric {k} = {v:.6g}")


def _print_summary(rep: dict, paths: dict, t: dict) -> None:
    c = rep["counts"]
    lo, hi = rep["pass_rate_95"]
    print(f"campaign {rep['campaign']}: {rep['runs']} runs, pass {c['pass']}, fail {c['fail']}, error {c['error']}"
          + (f", not run {c['missing']}" if c["missing"] else "")
          + f"; pass rate {report_mod._pct(rep['pass_rate'])} (95 % {report_mod._pct(lo)} - {report_mod._pct(hi)})")
    if t:
        print(f"  {t['runs']} runs in {t['wall_s']:.1f} s on {t['engine']} x{t['jobs']}: {t['runs_per_min']:.1f} runs/min; "
              f"{t['run_s_mean']:.2f} s per run process, engine overhead {t['overhead_s_per_run'] * 1000:.0f} ms per run "
              f"(engine start-up {t['startup_s']:.1f} s)")
    if rep.get("lockstep_disturbed"):
        print(f"  note: lockstep re-sent steps in {len(rep['lockstep_disturbed'])} runs (a loaded machine; "
              f"re-sent steps are idempotent, the flights are the same; see the report)")
    if rep.get("retried"):
        print(f"  retried after an error: {report_mod.retried_text(rep['retried'], limit=5)}")
    for name, d in rep["metrics"].items():
        if d.get("n"):
            print(f"  {name}: p50 {d['p50']:.4g}  p95 {d['p95']:.4g}  max {d['max']:.4g}")
    bad = [w for w in rep["worst"] if w["status"] != "pass"]
    for w in bad[:5]:
        print(f"  {w['status'].upper()} {w['run_id']}: {'; '.join(w['failures'])[:200]}")
        print(f"    {w['repro'][0]}")
    print(f"  report: {paths['md']}" + (f", {paths['png']}" if paths.get("png") else "") + f", {paths['junit']}")
