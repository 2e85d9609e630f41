"""Plant speed: microseconds per physics RK4 step and per lockstep cycle, for each stock airframe.

    python -m fcuemu.tools.bench.plant [--steps N] [--runs K] [--airframe NAME ...]

Numbers are the median over K runs of N iterations each, with the vehicle hovering with a small
rotor imbalance (noise on, gusts on, ground on), i.e. every code path of a normal flight:
  rk4_us     one fixed-step RK4 step (sim.integrator), the physics alone
  physics_us one physics step as Plant does it: gusts + RK4 + ground check + battery
  cycle_us   Plant.step(4000) + Plant.sample_sensors(): one 250 Hz lockstep cycle
  full_us    cycle + sample_gps() + truth() every cycle (an upper bound on what the link needs)
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time


def _hovering_plant(name: str):
    from fcuemu.sim.airframe import load_airframe
    from fcuemu.sim.dynamics import rest_state
    from fcuemu.sim.plant import Plant, PlantConfig

    af = load_airframe(name)
    p = Plant(af, PlantConfig(seed=1, gust_std_m_s=0.5, wind_ned_m_s=(2.0, 0.0, 0.0)))
    wh = af.hover_omega_rad_s()
    p.set_state(rest_state((0.0, 0.0, -30.0), 0.3, (wh,) * 4))
    p.set_actuators([wh / af.omega_max_rad_s * k for k in (1.0005, 1.0, 0.9995, 1.0)], True)
    return p


def _timed(fn, n: int) -> float:
    t0 = time.perf_counter()
    fn(n)
    return (time.perf_counter() - t0) / n * 1e6


def measure(name: str, steps: int = 20000, runs: int = 5) -> dict:
    """{rk4_us, physics_us, cycle_us, full_us} medians for one airframe."""
    results: dict[str, list[float]] = {"rk4_us": [], "physics_us": [], "cycle_us": [], "full_us": []}
    for _ in range(runs):
        p = _hovering_plant(name)
        rk4, c, h, wind = p._rk4, p.w_cmd, p._h, (2.0, 0.0, 0.0)
        x0 = p.x

        def rk4_loop(n, x=x0):
            for _ in range(n):
                x = rk4(x, c, h, wind)

        def physics_loop(n):
            for _ in range(n):
                p._physics_step(h)

        def cycle_loop(n):
            for _ in range(n):
                p.step(4000)
                p.sample_sensors()

        def full_loop(n):
            for _ in range(n):
                p.step(4000)
                p.sample_sensors()
                p.sample_gps()
                p.truth()

        results["rk4_us"].append(_timed(rk4_loop, steps))
        results["physics_us"].append(_timed(physics_loop, steps))
        p = _hovering_plant(name)
        results["cycle_us"].append(_timed(cycle_loop, steps))
        p = _hovering_plant(name)
        results["full_us"].append(_timed(full_loop, steps))
    return {k: statistics.median(v) for k, v in results.items()}


def main(argv: list[str] | None = None) -> int:
    from fcuemu.sim.airframe import list_airframes

    ap = argparse.ArgumentParser(prog="python -m fcuemu.tools.bench.plant", description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=20000, help="iterations per run (default 20000)")
    ap.add_argument("--runs", type=int, default=5, help="runs; the median is reported (default 5)")
    ap.add_argument("--airframe", action="append", help="airframe(s) to measure (default: all stock)")
    args = ap.parse_args(argv)
    names = args.airframe or list_airframes()
    print(f"plant speed, median of {args.runs} runs x {args.steps} iterations (microseconds per iteration)")
    print(f"{'airframe':<12}{'rk4_us':>9}{'physics_us':>12}{'cycle_us':>10}{'full_us':>9}{'x real time':>13}")
    for name in names:
        r = measure(name, args.steps, args.runs)
        print(f"{name:<12}{r['rk4_us']:>9.2f}{r['physics_us']:>12.2f}{r['cycle_us']:>10.2f}{r['full_us']:>9.2f}"
              f"{4000.0 / r['cycle_us']:>12.0f}x")
    print("x real time = 4000 us of vehicle time per cycle / cycle_us (the plant alone, no firmware, no link)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
