"""Cost of the estimator per IMU step: python -m fcuemu.tools.bench.estimator [--seconds S] [--repeat N]

Feeds pre-built samples at the sim's rates (IMU 250 Hz, mag 100 Hz, baro 50 Hz, GPS 10 Hz) of
a vehicle hovering and rocking gently, after convergence, and reports microseconds per step:
update_imu alone, and everything (update_imu + update_gps) per IMU step. Best of N runs.
"""

from __future__ import annotations

import argparse
import math
import random
import time

from fcuemu.fcu.estimator import Estimator
from fcuemu.fcu.topics import ACCEL_BITS, BARO_BITS, GYRO_BITS, MAG_BITS, GpsSample, SensorSample

G = 9.80665
DT_US = 4000


def make_samples(seconds: float, seed: int = 0):
    rng = random.Random(seed)
    gauss = rng.gauss
    samples, gps = [], {}
    lat0, lon0 = 47.397742, 8.545594
    for k in range(int(seconds * 1e6 / DT_US)):
        t_us = k * DT_US
        t = t_us * 1e-6
        roll, pitch = 0.05 * math.sin(0.7 * t), 0.04 * math.sin(0.5 * t + 1.0)
        droll, dpitch = 0.035 * math.cos(0.7 * t), 0.02 * math.cos(0.5 * t + 1.0)
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        accel = (G * sp + gauss(0, 0.05), -G * sr * cp + gauss(0, 0.05), -G * cr * cp + gauss(0, 0.05))
        gyro = (droll + gauss(0, 0.005), dpitch * cr + gauss(0, 0.005), -dpitch * sr + gauss(0, 0.005))
        mag = (0.21 * cp - 0.43 * sp, 0.21 * sr * sp + 0.43 * sr * cp, 0.21 * cr * sp + 0.43 * cr * cp)
        bits = ACCEL_BITS | GYRO_BITS
        if (k * 2) % 5 < 2:  # 100 Hz
            bits |= MAG_BITS
        if k % 5 == 0:       # 50 Hz
            bits |= BARO_BITS
        samples.append(SensorSample(t_us, accel, gyro, mag, 955.0, 488.0 + gauss(0, 0.12), 20.0, bits))
        if k % 25 == 0:      # 10 Hz
            gps[k] = GpsSample(t_us, 3, lat0 + gauss(0, 2e-6), lon0 + gauss(0, 3e-6), 488.0 + gauss(0, 0.3),
                               0.6, 0.9, (gauss(0, 0.05), gauss(0, 0.05), gauss(0, 0.05)), 12)
    return samples, gps


def run_once(samples, gps, warmup: int):
    est = Estimator()
    for k in range(warmup):  # converge first: the steady state is what runs for hours
        if k in gps:
            est.update_gps(gps[k])
        est.update_imu(samples[k])
    update_imu, update_gps = est.update_imu, est.update_gps
    t_gps = 0.0
    t0 = time.perf_counter()
    for k in range(warmup, len(samples)):
        g = gps.get(k)
        if g is not None:
            t1 = time.perf_counter()
            update_gps(g)
            t_gps += time.perf_counter() - t1
        update_imu(samples[k])
    total = time.perf_counter() - t0
    n = len(samples) - warmup
    n_gps = sum(1 for k in gps if k >= warmup)
    return (total - t_gps) / n * 1e6, total / n * 1e6, t_gps / max(1, n_gps) * 1e6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=40.0, help="vehicle seconds per run (default 40)")
    ap.add_argument("--repeat", type=int, default=5, help="runs; the best is reported (default 5)")
    args = ap.parse_args(argv)
    samples, gps = make_samples(args.seconds)
    warmup = 2 * 250
    best = min((run_once(samples, gps, warmup) for _ in range(args.repeat)), key=lambda r: r[1])
    imu_us, all_us, gps_us = best
    print(f"estimator: {imu_us:.2f} us per update_imu, {gps_us:.1f} us per update_gps, "
          f"{all_us:.2f} us per IMU step in all ({len(samples) - warmup} steps, best of {args.repeat})")
    print(f"  = {DT_US / all_us:.0f}x real time for the estimator alone at 250 Hz")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
