"""Training and test data for the learned detector: range images rendered by the sim's own ray caster.

Each sample is one look of a 72-sector rangefinder ring (sim.world.RangeSensor: 5 deg sectors, 20 m,
2 cm noise) from the origin, heading north, at 3 m, among 0-3 random obstacles (cylinders and boxes,
1.5-14 m away): the ranges as OBSTACLE_DISTANCE carries them (cm, max + 1 = nothing) and, per sector,
the labels the network learns: 1 at the sector nearest the centre bearing of each obstacle seen in full
(no nearer one hides any of it), with its radius (a box: the half-diagonal of its footprint), how much
farther its centre is than the range measured in that sector, and the centre's bearing within the sector.

    python -m fcuemu.tools.detector.data --samples 20000 --seed 1 --out data.npz
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from fcuemu.sim.world import Box, Cylinder, RangeSensor, World

SENSOR = RangeSensor(rate_hz=10.0, fov_deg=360.0, sectors=72, max_range_m=20.0, min_range_m=0.2, noise_std_m=0.02)
ALT_M = 3.0
N = SENSOR.sectors


def random_world(rng: np.random.Generator) -> World:
    obstacles = []
    for _ in range(int(rng.integers(0, 4))):
        for _try in range(20):
            d = rng.uniform(1.5, 14.0)
            b = rng.uniform(-math.pi, math.pi)
            n, e = d * math.cos(b), d * math.sin(b)
            if rng.random() < 0.6:
                o = Cylinder(n, e, rng.uniform(0.3, 2.0), 8.0)
                r = o.radius_m
            else:
                L, W = rng.uniform(0.5, 3.0), rng.uniform(0.5, 3.0)
                o = Box(n, e, L, W, 8.0, rng.uniform(-math.pi, math.pi))
                r = 0.5 * math.hypot(L, W)
            if d - r < 0.8:
                continue
            if all(math.hypot(n - p.north_m, e - p.east_m) > r + _radius(p) + 0.5 for p in obstacles):
                obstacles.append(o)
                break
    return World(tuple(obstacles), SENSOR)


def _radius(o) -> float:
    return o.radius_m if isinstance(o, Cylinder) else 0.5 * math.hypot(o.length_m, o.width_m)


def render(world: World, rng: np.random.Generator | None = None):
    """(ranges in m, inf = nothing; the index of the obstacle each ray hits first, -1 = none)."""
    angles = SENSOR.sector_angles_rad()
    ranges, first = [], []
    for a in angles:
        dn, de = math.cos(a), math.sin(a)
        best, k = math.inf, -1
        for i, o in enumerate(world.obstacles):
            t = o.ray_m(0.0, 0.0, ALT_M, dn, de)
            if t < best:
                best, k = t, i
        if best > SENSOR.max_range_m:
            best, k = math.inf, -1
        elif rng is not None:
            best = min(max(best + SENSOR.noise_std_m * float(rng.standard_normal()), SENSOR.min_range_m),
                       SENSOR.max_range_m)
        ranges.append(best)
        first.append(k)
    return ranges, first


def labels(world: World, first: list, ranges=None):
    """Per sector: (heat, radius, centre distance beyond the range measured there, bearing offset in sectors)
    for the obstacles seen whole."""
    heat = np.zeros(N, np.float32)
    reg = np.zeros((3, N), np.float32)
    inc = math.radians(SENSOR.increment_deg)
    for i, o in enumerate(world.obstacles):
        r, d = _radius(o), math.hypot(o.north_m, o.east_m)
        if d - r > SENSOR.max_range_m:
            continue
        bearing = math.atan2(o.east_m, o.north_m)
        half = math.asin(min(1.0, r / d))
        span = [k for k in range(N) if abs((k * inc - bearing + math.pi) % (2 * math.pi) - math.pi) <= half]
        mine = [k for k in span if first[k] == i]
        if not mine or len(mine) < max(1, int(0.8 * len(span))):
            continue  # hidden in part: not to be reported from this look
        c = int(round(bearing / inc)) % N
        off = ((bearing - c * inc + math.pi) % (2 * math.pi) - math.pi) / inc
        heat[c] = 1.0
        seen = ranges[c] if ranges is not None and math.isfinite(ranges[c]) else 0.0
        reg[:, c] = (r, d - seen, off)
    return heat, reg


def to_cm(ranges) -> np.ndarray:
    max_cm = int(round(SENSOR.max_range_m * 100))
    return np.array([max_cm + 1 if not math.isfinite(v) else int(round(v * 100)) for v in ranges], np.int32)


def features(distances_cm: np.ndarray, max_cm: int) -> np.ndarray:
    """The network's input from OBSTACLE_DISTANCE distances (..., 72): (nearness, hit), shape (..., 2, 72)."""
    d = np.asarray(distances_cm, np.float32)
    hit = (d <= max_cm).astype(np.float32)
    near = np.where(hit > 0, 1.0 - np.minimum(d, max_cm) / max_cm, 0.0).astype(np.float32)
    return np.stack([near, hit], axis=-2)


def generate(samples: int, seed: int):
    rng = np.random.default_rng(seed)
    X = np.zeros((samples, 2, N), np.float32)
    H = np.zeros((samples, N), np.float32)
    R = np.zeros((samples, 3, N), np.float32)
    worlds = []
    max_cm = int(round(SENSOR.max_range_m * 100))
    for s in range(samples):
        w = random_world(rng)
        ranges, first = render(w, rng)
        X[s] = features(to_cm(ranges), max_cm)
        H[s], R[s] = labels(w, first, ranges)
        worlds.append(w)
    return X, H, R, worlds


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m fcuemu.tools.detector.data", description=__doc__.split("\n")[0])
    p.add_argument("--samples", type=int, default=20000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    X, H, R, _ = generate(a.samples, a.seed)
    np.savez_compressed(a.out, X=X, H=H, R=R)
    print(f"{a.samples} range images, {int(H.sum())} labelled obstacles -> {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
