"""Snapshots: how long a save and a restore take, and what fanning a campaign out of one saves.

    python -m fcuemu.tools.bench.snapshot [--reps N] [--runs-pil N] [--runs-mil N] [--jobs J] [--skip-campaign]

Prints markdown for BENCHMARKS.md. Measured:
- MIL: MilVehicle.snapshot() / restore() of a vehicle flying a mission (bytes, no file);
- the processes (UDP and the serial link): SimVehicle.snapshot(path) and restore(path) as a
  client sees them (COMMAND_LONG to the final COMMAND_ACK, both processes' parts, the files),
  into the same vehicle and into a freshly started one;
- a campaign "GPS lost at 5 m, in wind": each run flying from the ground (take off, 12 s to the
  state, then the fault) against the same runs fanned out of a snapshot of that state.
Benchmarks, not tests: nothing here passes or fails.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib

GROUND = """name = "gps-loss-from-the-ground"
duration_s = 25.0
seed = 3
[[events]]
t = 1.0
action = "arm"
[[events]]
t = 1.0
action = "takeoff"
alt_m = 5.0
[[events]]
t = 12.0
action = "fault"
name = "gps_lost"
value = 1.0
[[assert]]
name = "down without GPS"
signal = "alt"
after_s = 24.5
max = 0.3
"""
FANOUT = """name = "gps-loss-from-a-snapshot"
start_from = "at-5m.fcuemu-snapshot"
duration_s = 13.0
[[events]]
t = 0.0
action = "fault"
name = "gps_lost"
value = 1.0
[[assert]]
name = "down without GPS"
signal = "alt"
after_s = 12.5
max = 0.3
"""
CAMPAIGN = """name = "{name}"
scenario = "{scenario}"
runs = {runs}
seed = 11
steps = "none"
[vary]
wind.speed_m_s = {{ uniform = [0.0, 3.0] }}
wind.from_deg = {{ uniform = [0.0, 360.0] }}
"""


def _ms(values) -> str:
    return f"{statistics.median(values) * 1e3:.1f} ms ({min(values) * 1e3:.1f}–{max(values) * 1e3:.1f})"


def mil_times(reps: int) -> dict:
    from fcuemu.tools.mil import MilVehicle
    from fcuemu.tools.vehicle import m

    v = MilVehicle(seed=1)
    v.run_to(1_000_000)
    v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    v.command(m.MAV_CMD_NAV_TAKEOFF)
    v.run_to(8_000_000)
    save, load = [], []
    for _ in range(reps):
        t0 = time.perf_counter()
        data = v.snapshot()
        save.append(time.perf_counter() - t0)
        v.run_to(v.time_us + 40_000)
        t0 = time.perf_counter()
        v.restore(data)
        load.append(time.perf_counter() - t0)
    return {"save": save, "restore": load, "bytes": len(data)}


def process_times(link: str, reps: int, tmp: str) -> dict:
    from fcuemu.tools.vehicle import SimVehicle, m

    path = os.path.join(tmp, f"{link}.snap")
    save, same, fresh = [], [], []
    with SimVehicle(seed=1, link=link, peer_timeout_s=5.0) as v:
        v.run_for(1.0)
        v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        v.command(m.MAV_CMD_NAV_TAKEOFF)
        v.run_for(7.0)
        for _ in range(reps):
            t0 = time.perf_counter()
            v.snapshot(path)
            save.append(time.perf_counter() - t0)
            v.step(10)
            t0 = time.perf_counter()
            v.restore(path)
            same.append(time.perf_counter() - t0)
    for _ in range(max(1, reps // 3)):
        with SimVehicle(seed=1, link=link, peer_timeout_s=5.0) as v:
            t0 = time.perf_counter()
            v.restore(path)
            fresh.append(time.perf_counter() - t0)
    return {"save": save, "same": same, "fresh": fresh, "bytes": os.path.getsize(path)}


def _snapshot_at_5m(directory: str) -> None:
    """The ground scenario's flight (MIL, no wind), saved just before the fault."""
    from fcuemu.tools.scenario.drivers import MilDriver
    from fcuemu.tools.scenario.format import parse
    from fcuemu.tools.scenario.runner import ScenarioRunner

    sc = parse(tomllib.loads(GROUND))
    d = MilDriver(sc)
    runner = ScenarioRunner(sc, d)
    for ev in sc.events:
        if ev.t_us < 12_000_000:
            d.run_to(ev.t_us)
            runner._apply(ev)
    d.run_to(12_000_000)
    d.v.snapshot(os.path.join(directory, "at-5m.fcuemu-snapshot"))


def campaign_times(directory: str, runs_pil: int, runs_mil: int, jobs: int) -> list:
    _snapshot_at_5m(directory)
    for name, text in (("ground", GROUND), ("fanout", FANOUT)):
        with open(os.path.join(directory, f"{name}.toml"), "w") as f:
            f.write(text)
    rows = []
    for mode, runs in (("pil", runs_pil), ("mil", runs_mil)):
        for name in ("ground", "fanout"):
            cfile = os.path.join(directory, f"c-{name}-{mode}.toml")
            with open(cfile, "w") as f:
                f.write(CAMPAIGN.format(name=f"{name}-{mode}", scenario=f"{name}.toml", runs=runs))
            argv = [sys.executable, "-m", "fcuemu.tools.cli", "campaign", cfile, "--jobs", str(jobs), "--fresh",
                    "--no-report", "--out", os.path.join(directory, f"out-{name}-{mode}")]
            if mode == "mil":
                argv.append("--mil")
            t0 = time.monotonic()
            r = subprocess.run(argv, capture_output=True, text=True)
            wall = time.monotonic() - t0
            last = (r.stdout.strip().splitlines() or [r.stderr.strip()])[-1]
            rows.append((mode, name, runs, wall, r.returncode))
            print(f"  campaign {name} {mode}: {wall:.1f} s (exit {r.returncode}): {last}", file=sys.stderr)
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m fcuemu.tools.bench.snapshot")
    p.add_argument("--reps", type=int, default=10)
    p.add_argument("--runs-pil", type=int, default=20)
    p.add_argument("--runs-mil", type=int, default=100)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--skip-campaign", action="store_true")
    a = p.parse_args(argv)
    tmp = tempfile.mkdtemp(prefix="fcuemu-bench-snap-")
    load = os.getloadavg()[0]
    mil = mil_times(a.reps * 3)
    print("| where | save | restore (same vehicle) | restore (fresh vehicle) | file |")
    print("| --- | ---: | ---: | ---: | ---: |")
    print(f"| MIL (in-process, bytes) | {_ms(mil['save'])} | {_ms(mil['restore'])} | - | {mil['bytes'] / 1e3:.0f} kB |")
    for link in ("udp", "serial"):
        t = process_times(link, a.reps, tmp)
        print(f"| processes, {link} link (client round trip) | {_ms(t['save'])} | {_ms(t['same'])} | "
              f"{_ms(t['fresh'])} | {t['bytes'] / 1e3:.0f} kB |")
    if not a.skip_campaign:
        rows = campaign_times(tmp, a.runs_pil, a.runs_mil, a.jobs)
        print()
        print("| mode | runs | from the ground (25 s each) | fanned out of a snapshot (13 s each) | saved |")
        print("| --- | ---: | ---: | ---: | ---: |")
        for mode in ("pil", "mil"):
            g = next(r for r in rows if r[0] == mode and r[1] == "ground")
            f = next(r for r in rows if r[0] == mode and r[1] == "fanout")
            print(f"| {mode.upper()} | {g[2]} | {g[3]:.1f} s | {f[3]:.1f} s | {100 * (1 - f[3] / g[3]):.0f} % |")
    print(f"\nload average at start {load:.2f}; {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
