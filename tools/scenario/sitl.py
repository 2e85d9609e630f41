"""`fcuemu sitl --scenario NAME|FILE`: fly a scenario on the real processes with no client, print the verdict."""

from __future__ import annotations

import sys
import time

from ..launcher import EXIT_CHILD_DIED, LaunchError
from ..vehicle import VehicleError
from .assertions import evaluate_all
from .drivers import PilDriver
from .format import ScenarioError, load
from .runner import ScenarioRunner


def fly(spec, scenario_name: str, seed_given: bool, airframe_given: bool, duration_s: float | None = None) -> int:
    """Run the scenario on a vehicle built from `spec` (the sitl options); exit status 0 when it passes.

    `--seed`, `--airframe` and `--duration` given on the command line override the scenario's."""
    overrides = {"seed": spec.seed if seed_given else None, "airframe": spec.airframe if airframe_given else None,
                 "duration_s": duration_s}
    try:
        sc = load(scenario_name, **overrides)
    except ScenarioError as e:
        print(f"fcuemu sitl: {e}", file=sys.stderr)
        return 2
    spec.duration_s = None  # the scenario ends the run, not the sim
    wall0 = time.monotonic()
    try:
        driver = PilDriver(sc, spec=spec, log_dir=spec.log_dir)
        try:
            run = ScenarioRunner(sc, driver).run()
        finally:
            driver.stop()
    except (LaunchError, VehicleError) as e:  # a process died or stopped answering: say so, in one line
        print(f"fcuemu sitl: scenario {sc.name}: {e}", file=sys.stderr)
        return EXIT_CHILD_DIED
    wall = time.monotonic() - wall0
    print(f"scenario {sc.name} ({sc.airframe}, {sc.controller}, seed {sc.seed}): {sc.duration_s:.1f} s of vehicle "
          f"time in {wall:.2f} s wall ({sc.duration_s / wall:.1f}x)")
    for t, action, result in run.command_results:
        if result != 0:
            print(f"  t={t:6.2f} s {action}: refused (MAV_RESULT {result})")
    results = evaluate_all(sc, run)
    for r in results:
        values = ", ".join(f"{k} {v:.3g}" for k, v in r.values.items())
        print(f"  {'PASS' if r.passed else 'FAIL'}  {r.name}: {values}{'' if r.passed else ' -- ' + r.message}")
    s = driver.summaries().get("fcu") or {}
    if s.get("tasks"):
        overruns = {n: t["overruns"] for n, t in s["tasks"].items() if t["overruns"]}
        print(f"  fcu real-time factor {s.get('rtf', 0):.1f}x; task overruns: {overruns or 'none'}")
    if spec.log_dir:
        print(f"  logs: {spec.log_dir}")
    ok = all(r.passed for r in results) and all(res == 0 for _, _, res in run.command_results)
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1
