"""`fcuemu pil`: fly a scenario as MIL and as PIL, compare signal by signal, report.

    fcuemu pil --scenario seed000-trajectory [--link udp|serial] [--seed N] [--report DIR] [--junit FILE]
    fcuemu pil --scenario hover --speeds 0,1          # PIL at several speed factors must be identical
    fcuemu pil --all [--jobs N] [--report DIR]        # every built-in scenario, in parallel over the cores

Exit status 0 only when every comparison, speed check and flight assertion passes.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from fcuemu.iolib import argtypes as at
from fcuemu.iolib.args import parse_assignments

from ..scenario import ScenarioError, list_builtin, load


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--scenario", help="built-in scenario name or a TOML file")
    g.add_argument("--all", action="store_true", help="every built-in scenario")
    p.add_argument("--link", choices=("udp", "serial"), default="udp", help="fcu <-> sim link of the PIL run")
    from ..airframes import airframe_arg

    p.add_argument("--seed", type=at.int_range(0, 2**63 - 1), default=None, help="override the scenario's seed")
    p.add_argument("--airframe", default=None, type=airframe_arg, help="override the scenario's airframe")
    p.add_argument("--report", default=None, metavar="DIR", help="write report.json, report.md and plots here")
    p.add_argument("--junit", default=None, metavar="FILE", help="write JUnit XML")
    p.add_argument("--speeds", default="0", type=at.numbers_list(0, what="speed factors"),
                   help="PIL speed factors, comma-separated (results must be identical)")
    p.add_argument("--jobs", type=at.int_range(1, 1024), default=os.cpu_count() or 2,
                   help="parallel scenarios with --all")
    p.add_argument("--pil-set", action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter in the PIL firmware only (to see the comparison fail)")
    p.add_argument("--mil-unquantized", action="store_true",
                   help="MIL without the wire's float32 quantization (measures what it costs)")


def _parse_sets(items) -> dict:
    from fcuemu.iolib.schema import SchemaError

    from ..scenario.schema import check_params

    try:
        return check_params(parse_assignments(items, "--pil-set"), "--pil-set")
    except (ValueError, SchemaError) as e:
        raise at.InputError(str(e).replace("--pil-set.", "--pil-set ", 1)) from None


def run_scenario(name: str, *, link="udp", seed=None, airframe=None, speeds=(0.0,), report_dir=None,
                 pil_params=None, mil_quantize=True) -> dict:
    """MIL, then PIL at each speed; compare; assert; returns the report dict (and writes it)."""
    from ..scenario.assertions import evaluate_all
    from ..scenario.drivers import MilDriver, PilDriver
    from ..scenario.runner import ScenarioRunner
    from . import report as rep
    from .compare import compare

    sc = load(name, seed=seed, airframe=airframe)
    timings = {}
    t0 = time.monotonic()
    mil = ScenarioRunner(sc, MilDriver(sc, quantize=mil_quantize)).run()
    timings["mil"] = time.monotonic() - t0
    pils, profile = [], {}
    for speed in speeds:
        t0 = time.monotonic()
        driver = PilDriver(sc, link=link, speed=speed, params=pil_params)
        try:
            pils.append(ScenarioRunner(sc, driver).run())
        finally:
            driver.stop()
        timings[f"pil_speed_{speed:g}"] = time.monotonic() - t0
        if not profile:
            profile = (driver.summaries().get("fcu") or {}).get("tasks", {})
    pil = pils[0]
    comparison = compare(mil, pil, sc.tolerances)
    differing = []
    for other in pils[1:]:
        for part in ("sim", "fcu"):
            a, b = getattr(pil, part), getattr(other, part)
            import numpy as np

            for col in a:
                if len(a[col]) != len(b[col]) or not np.array_equal(a[col], b[col], equal_nan=True):
                    differing.append(f"{part}.{col}")
    speed_check = {"speeds": list(speeds), "identical": not differing, "differing": differing[:10]}
    assertions = evaluate_all(sc, pil)
    r = rep.result_dict(sc, comparison, speed_check, assertions, profile, pil.command_results, timings, link,
                        list(speeds))
    if report_dir:
        rep.write(report_dir, r, mil, pil)
    return r


def _summary_line(r: dict) -> str:
    c = r["comparison"]
    worst = max((g["max_abs_error"] for g in c["groups"].values()), default=0.0)
    asserts = sum(a["passed"] for a in r["assertions"])
    why = ""
    if not c["passed"]:
        why = " first out of tolerance: " + ", ".join(c["first_divergence"][:3])
    return (f"{'PASS' if r['passed'] else 'FAIL'}  {r['scenario']:<34} MIL vs PIL max |err| {worst:.2g}, "
            f"assertions {asserts}/{len(r['assertions'])}, "
            f"speeds {'identical' if r['speed_invariance']['identical'] else 'DIFFER'}{why}")


def _die_with(parent_pid: int) -> None:
    """In a pool worker: end with the `pil --all` that started it, however that ends (kill -9 too); the
    worker's vehicles (sim, fcu) end with the worker in turn (tools/child.py)."""
    import ctypes
    import signal

    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent_pid:
        os._exit(1)


def _worker(args) -> dict:
    name, kw = args
    try:
        return run_scenario(name, **kw)
    except Exception as e:  # a crashed scenario is a failed scenario, with the reason
        return {"scenario": name, "passed": False, "error": f"{type(e).__name__}: {e}",
                "comparison": {"passed": False, "groups": {}, "first_divergence": [], "length_mismatch": str(e),
                               "signals": [], "samples": 0},
                "speed_invariance": {"speeds": [], "identical": False, "differing": []}, "assertions": [],
                "commands": [], "profile": {}, "timings_s": {}}


def run(args) -> int:
    from ..preflight import writable_dir

    speeds = args.speeds
    if args.report:
        writable_dir("--report", args.report)
    if args.junit:
        writable_dir("--junit", os.path.dirname(os.path.abspath(args.junit)))
    kw = dict(link=args.link, seed=args.seed, airframe=args.airframe, speeds=speeds,
              pil_params=_parse_sets(args.pil_set), mil_quantize=not args.mil_unquantized)
    names = list_builtin() if args.all else [args.scenario]
    try:
        for n in names:
            load(n, seed=args.seed, airframe=args.airframe)  # fail early, with one clear line, on a bad scenario
    except ScenarioError as e:
        print(f"fcuemu pil: {e}", file=sys.stderr)
        return 2
    reports = []
    t0 = time.monotonic()
    if len(names) == 1:
        r = _worker((names[0], {**kw, "report_dir": args.report}))
        reports.append(r)
        _print_single(r)
    else:
        from concurrent.futures import ProcessPoolExecutor, as_completed

        jobs = max(1, min(args.jobs, len(names)))
        with ProcessPoolExecutor(max_workers=jobs, initializer=_die_with, initargs=(os.getpid(),)) as pool:
            futures = [pool.submit(_worker, (n, {**kw, "report_dir": os.path.join(args.report, n)
                                                 if args.report else None})) for n in names]
            for i, fut in enumerate(as_completed(futures), 1):
                reports.append(fut.result())
                passed = sum(r["passed"] for r in reports)
                elapsed = time.monotonic() - t0
                eta = elapsed / i * (len(names) - i)
                bar = "#" * (20 * i // len(names))
                sys.stderr.write(f"\r[{bar:<20}] {i}/{len(names)}  pass {passed}  fail {i - passed}  "
                                 f"eta {eta:4.0f} s ")
                sys.stderr.flush()
        sys.stderr.write("\n")
        reports.sort(key=lambda r: names.index(r["scenario"]))
        for r in reports:
            print(_summary_line(r) + (f"  ({r['error']})" if r.get("error") else ""))
    ok = all(r["passed"] for r in reports)
    print(f"{sum(r['passed'] for r in reports)}/{len(reports)} scenarios passed in {time.monotonic() - t0:.1f} s")
    if args.junit:
        from .report import junit

        junit(args.junit, reports)
    if args.report and len(names) > 1:
        from .report import write_index

        write_index(args.report, reports)
    return 0 if ok else 1


def _print_single(r: dict) -> None:
    if r.get("error"):
        print(f"FAIL  {r['scenario']}: {r['error']}")
        return
    c = r["comparison"]
    print(f"scenario {r['scenario']}: {c['samples']} steps compared")
    for g, v in c["groups"].items():
        print(f"  {g:<10} {'pass' if v['passed'] else 'FAIL'}  max |PIL - MIL| = {v['max_abs_error']:.3g}")
    for s in [s for s in c["signals"] if not s["passed"]][:8]:
        print(f"    {s['group']}.{s['signal']}: out of tolerance from t = {s['first_out_s']:.3f} s, "
              f"max {s['max_abs_error']:.3g} (tolerance {s['tol_abs']:g})")
    sp = r["speed_invariance"]
    if len(sp["speeds"]) > 1:
        print(f"  speeds {sp['speeds']}: {'identical' if sp['identical'] else 'DIFFERENT'}")
    for a in r["assertions"]:
        print(f"  {'PASS' if a['passed'] else 'FAIL'}  {a['name']}" + ("" if a["passed"] else f": {a['message']}"))
    prof = r["profile"]
    if prof:
        total = sum(t["period_share_pct"] for t in prof.values())
        worst = max(prof.items(), key=lambda kv: kv[1]["p99_us"])
        print(f"  fcu profile: {total:.1f} % of the control period on average; slowest p99: {worst[0]} "
              f"{worst[1]['p99_us']} us; overruns: "
              f"{ {n: t['overruns'] for n, t in prof.items() if t['overruns']} or 'none'}")
    print("PASS" if r["passed"] else "FAIL")
