"""`fcuemu bench`: measure speed and write BENCHMARKS.md (medians of several runs, min and max shown).

    fcuemu bench [--runs 3] [--seconds 60] [--out BENCHMARKS.md] [--only sitl_udp,mil,...]

The goals are for what users run: `fcuemu sitl --speed 0` with both links on and a client listening
on each, start-up included (sitl_udp, sitl_serial); the lockstep_* figures are the flight alone with
the GCS link off, kept beside them. A fixed pure-Python loop (users.reference_loop_ms) is timed before
every run, so that figures from different machines (or a loaded one) can be compared.

Benchmarks, not tests: the machines are shared and noisy, so nothing here passes or fails;
the goals are printed beside the numbers.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import time

GOALS = {
    "sitl_udp_rtf": (">=", 50.0, "x"), "sitl_serial_rtf": (">=", 40.0, "x"), "mil_rtf": (">=", 200.0, "x"),
    "realtime_p99_us": ("<=", 100.0, "us"), "realtime_missed": ("<=", 0, ""),
    "mavsdk_connect_to_armable_s": ("<=", 2.0, "s"), "mission_upload_100_s": ("<=", 0.5, "s"),
    "first_heartbeat_s": ("<=", 0.3, "s"),
}


BENCHES = ("sitl_udp", "sitl_serial", "lockstep_udp", "lockstep_pty", "mil", "micro", "campaign", "procstart",
           "realtime", "mavsdk", "mission", "start", "services")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from fcuemu.iolib import argtypes as at

    p.add_argument("--runs", type=at.int_range(1, 1000), default=3, help="repetitions per measurement (median reported)")
    p.add_argument("--seconds", type=at.number(0, 86_400, lo_open=True), default=60.0,
                   help="vehicle seconds per lockstep/MIL/real-time run")
    p.add_argument("--out", default="BENCHMARKS.md", help="markdown file to write")
    p.add_argument("--only", default=None, type=at.one_of_list(BENCHES, "benchmark"),
                   help="comma-separated subset: " + ", ".join(BENCHES))
    p.add_argument("--campaign-runs", type=at.int_range(2, 100_000), default=40,
                   help="PIL runs of the campaign measurement (the MIL one runs 5 times as many)")


def machine() -> str:
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    load = os.getloadavg()
    return (f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, Python "
            f"{platform.python_version()}; load average at start {load[0]:.2f}; {_bytecode()}")


def _bytecode() -> str:
    """Start-up times depend on it: without cached bytecode every process compiles our modules."""
    import importlib.util

    from fcuemu.fcu import process

    cached = os.path.exists(importlib.util.cache_from_source(process.__file__))
    note = "bytecode cached" if cached else "no cached bytecode (each process compiles fcuemu's modules, ~0.1 s)"
    if os.environ.get("PYTHONDONTWRITEBYTECODE"):
        note += ", PYTHONDONTWRITEBYTECODE set"
    return note


def _stats(values: list) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values), "n": len(values)}


def run(args) -> int:
    from . import clients, lockstep, users
    from .control import run as control_run
    from .plant import measure as plant_measure

    from ..preflight import writable_dir

    writable_dir("--out", os.path.dirname(os.path.abspath(args.out)))
    wanted = set(args.only or BENCHES)
    results: dict[str, dict] = {}
    notes: dict[str, str] = {}
    t0 = time.monotonic()

    def rep(name, fn, key, note_fn=None, runs=None):
        vals, refs, extra = [], [], None
        runs = runs or args.runs
        for i in range(runs):
            refs.append(users.reference_loop_ms())  # the machine's speed just before (load changes it)
            r = fn()
            vals.append(r[key] if isinstance(r, dict) else r)
            extra = r
            print(f"  {name} run {i + 1}/{runs}: {vals[-1]:.3f} (reference loop {refs[-1]:.1f} ms, "
                  f"load {os.getloadavg()[0]:.1f})", flush=True)
        results[name] = _stats(vals)
        results[name]["ref_ms"] = statistics.median(refs)
        results[name]["load"] = os.getloadavg()[0]
        if note_fn and extra:
            notes[name] = note_fn(extra)

    print(f"fcuemu bench on {machine()}", flush=True)
    if "sitl_udp" in wanted:
        rep("sitl_udp_rtf", lambda: users.sitl_rtf(args.seconds, "udp"), "rtf",
            lambda r: f"`fcuemu sitl --scenario hover --duration {args.seconds:g} --speed 0`, both links on, a client "
                      f"listening on each (API {r['api_packets']}, GCS {r['gcs_packets']} datagrams), measured from "
                      f"the launch to the exit; the flight alone took {r['inside_wall_s']:.2f} s")
    if "sitl_serial" in wanted:
        rep("sitl_serial_rtf", lambda: users.sitl_rtf(args.seconds, "serial"), "rtf",
            lambda r: f"the same with `--link serial`; the flight alone took {r['inside_wall_s']:.2f} s")
    if "lockstep_udp" in wanted:
        rep("lockstep_udp_rtf", lambda: lockstep.lockstep_rtf(args.seconds, "udp"), "rtf",
            lambda r: f"API link delivered {r['api_packets']} datagrams, {r['api_bytes'] / 1e3:.0f} kB")
    if "lockstep_pty" in wanted:
        rep("lockstep_pty_rtf", lambda: lockstep.lockstep_rtf(args.seconds, "serial"), "rtf")
    if "mil" in wanted:
        rep("mil_rtf", lambda: lockstep.mil_rtf(args.seconds), "rtf")
    if "micro" in wanted:
        rep("plant_rk4_us", lambda: plant_measure("luukkonen", 20000, 1), "rk4_us")
        rep("plant_cycle_us", lambda: plant_measure("luukkonen", 20000, 1), "cycle_us")
        rep("control_chain_us", lambda: control_run(20000), "chain.step")
    if "campaign" in wanted:
        n = args.campaign_runs
        rep("campaign_pil_runs_per_min", lambda: users.campaign_runs_per_min(n, mil=False), "runs_per_min",
            lambda r: f"`fcuemu campaign --jobs 2`, {n} runs of a 7 s take-off and hover (wind, seeds), "
                      f"engine start-up included", runs=1)
        rep("campaign_mil_runs_per_min", lambda: users.campaign_runs_per_min(n * 5, mil=True), "runs_per_min",
            lambda r: f"the same with `--mil`, {n * 5} runs", runs=1)
    if "procstart" in wanted:
        rep("fcu_process_start_s", lambda: users.process_start_s("fcu"), "start_s",
            lambda r: "`python -m fcuemu.fcu` alone (default links, no sim) to its ready line: interpreter, "
                      "imports, set-up; `fcuemu sitl` hides most of it behind its own start (tools/launcher.py prestart)")
        rep("sim_process_start_s", lambda: users.process_start_s("sim"), "start_s")
    if "realtime" in wanted:
        runs = []
        for i in range(args.runs):
            runs.append(lockstep.realtime_jitter(args.seconds))
            print(f"  realtime run {i + 1}/{args.runs}: {runs[-1]}", flush=True)
        results["realtime_p50_us"] = _stats([r["p50_us"] for r in runs])
        results["realtime_p99_us"] = _stats([r["p99_us"] for r in runs])
        results["realtime_max_us"] = _stats([r["max_us"] for r in runs])
        results["realtime_missed"] = _stats([r["missed_periods"] for r in runs])
        notes["realtime"] = (f"{runs[-1].get('ticks', 0)} ticks a run; the fcu's loop ran "
                             f"{runs[-1].get('scheduling', 'SCHED_OTHER')}")
    if "mavsdk" in wanted:
        # A script connecting to a running vehicle, 2.5 s after it was ready: half a heartbeat
        # period into the 1 Hz cycle, the mean case (discovery and health wait for a HEARTBEAT).
        rep("mavsdk_connect_to_armable_s", lambda: clients.mavsdk_connect_to_armable(2.5), "from_connect_s",
            lambda r: f"from add_any_connection, 2.5 s after the vehicle was up; {r['from_discovery_s']:.2f} s "
                      f"of it after mavsdk discovered the autopilot (MAVSDK publishes health on each 1 Hz "
                      f"HEARTBEAT, as with PX4)")
        rep("mavsdk_launch_to_armable_s", clients.mavsdk_connect_to_armable, "from_launch_s",
            lambda r: f"a script started with the vehicle: from the launch; both processes ready after "
                      f"{r['processes_ready_s']:.2f} s")
    if "mission" in wanted:
        rep("mission_upload_100_s", lambda: clients.mission_upload(100), "upload_s")
    if "start" in wanted:
        rep("first_heartbeat_s", clients.first_heartbeat, "first_heartbeat_s")
    if "services" in wanted:
        from . import services

        rep("log_download_udp_kB_s", lambda: services.log_download_udp(30.0), "log_kB_s",
            lambda r: f"a {r['log_kB']:.0f} kB ULog (30 s armed) over the API link (UDP), vehicle at speed 1; "
                      f"FTP burst read of the same file {r['ftp_kB_s']:.0f} kB/s; core tasks over budget in "
                      f"{r['core_overrun_pct_download']:.1f} % of their runs during the download, "
                      f"{r['core_overrun_pct_idle']:.1f} % as long again without (`top` over the shell); "
                      f"transfers task p99 "
                      f"{r['transfers_p99_us']:.0f} us, max {r['transfers_max_us']:.0f} us; ulog task mean "
                      f"{r['ulog_mean_us']:.0f} us")
        rep("log_download_57600_kB_s", lambda: services.log_download_radio(8.0, 57600), "log_kB_s",
            lambda r: f"a {r['log_kB']:.0f} kB ULog over the API link behind an emulated 57600 baud radio "
                      f"({r['line_kB_s']:.2f} kB/s line, telemetry streams sharing it), speed 1; core-task "
                      f"overruns {r['core_overruns']} of {r['core_runs']} runs")
    write(args.out, results, notes, args, time.monotonic() - t0)
    print(f"wrote {args.out}")
    return 0


def write(path: str, results: dict, notes: dict, args, elapsed_s: float) -> None:
    cmd = "fcuemu bench " + " ".join(sys.argv[2:]) if len(sys.argv) > 2 else "fcuemu bench"
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    except OSError:
        rev = "?"
    lines = [f"<!-- written by `{cmd}` -->", "## Measured", "",
             f"Machine: {machine()}. Commit {rev}. Command: `{cmd}` ({elapsed_s:.0f} s). "
             f"Each number is the median of {args.runs} runs (min .. max).", "",
             "The reference loop (tools/bench/users.py: a fixed pure-Python loop, best of 3, ms) was timed "
             "before each run: a figure from another machine compares after scaling by the two references.", "",
             "| measurement | median | min .. max | goal | reference loop ms | load after |",
             "|---|---|---|---|---|---|"]
    for name, s in results.items():
        goal = GOALS.get(name)
        g = f"{goal[0]} {goal[1]:g} {goal[2]}" if goal else ""
        if goal:
            ok = s["median"] >= goal[1] if goal[0] == ">=" else s["median"] <= goal[1]
            g += " (met)" if ok else " (**not met**)"
        ref = f"{s['ref_ms']:.1f}" if "ref_ms" in s else ""
        load = f"{s['load']:.1f}" if "load" in s else ""
        lines.append(f"| {name} | {s['median']:.3g} | {s['min']:.3g} .. {s['max']:.3g} | {g} | {ref} | {load} |")
    if notes:
        lines += [""] + [f"- {k}: {v}" for k, v in notes.items()]
    section = "\n".join(lines) + "\n"
    # Keep the sections other tools own (e.g. "## Campaigns"), replace ours.
    old = open(path, encoding="utf-8").read() if os.path.exists(path) else "# Benchmarks\n\n"
    start = old.find("<!-- written by `fcuemu bench")
    if start >= 0:
        end = old.find("\n## ", old.find("## Measured", start) + 1)
        old = old[:start] + (old[end + 1:] if end >= 0 else "")
    with open(path, "w", encoding="utf-8") as f:
        f.write(old.rstrip() + "\n\n" + section)
