"""Accuracy of a detector on sim-rendered range images it was not trained on: recall of the obstacles seen
whole, precision of what it reports, centre and radius errors; the geometric detector on the same images.

    python -m fcuemu.tools.detector.evaluate [MODEL.onnx] --samples 2000 --seed 1001
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from ..avoidance import GeometricDetector, Pose, scan_from_obstacle_distance
from .data import SENSOR, _radius, generate, labels, render, to_cm


def _scan(cm):
    from types import SimpleNamespace

    d = list(cm) + [65535] * (72 - len(cm))
    return scan_from_obstacle_distance(SimpleNamespace(distances=d, increment=5, increment_f=SENSOR.increment_deg,
                                                       angle_offset=0.0, max_distance=int(SENSOR.max_range_m * 100)))


def score(detector, worlds, images) -> dict:
    tp = fp = seen = 0
    centre, radius = [], []
    for w, (cm, heat) in zip(worlds, images):
        found = detector.detect(_scan(cm), Pose(0.0, 0.0, 0.0))
        whole = [o for o, h in zip(w.obstacles, heat) if h]
        seen += len(whole)
        matched = set()
        for d in found:
            best = None
            for i, o in enumerate(w.obstacles):
                e = math.hypot(d.north_m - o.north_m, d.east_m - o.east_m)
                if e <= max(0.5, 0.5 * _radius(o)) and (best is None or e < best[0]):
                    best = (e, i)
            if best is None:
                fp += 1
                continue
            tp += 1
            if w.obstacles[best[1]] in whole and best[1] not in matched:
                matched.add(best[1])
                centre.append(best[0])
                radius.append(abs(d.radius_m - _radius(w.obstacles[best[1]])))
        # recall counts obstacles seen whole that were found
    recall = len(centre) / seen if seen else 1.0
    precision = tp / (tp + fp) if tp + fp else 1.0
    return {"recall": round(recall, 4), "precision": round(precision, 4),
            "centre_error_m_median": round(float(np.median(centre)), 3) if centre else None,
            "centre_error_m_p90": round(float(np.percentile(centre, 90)), 3) if centre else None,
            "radius_error_m_median": round(float(np.median(radius)), 3) if radius else None,
            "obstacles_seen_whole": seen}


def test_set(samples: int, seed: int):
    rng = np.random.default_rng(seed)
    from .data import random_world

    worlds, images = [], []
    for _ in range(samples):
        w = random_world(rng)
        ranges, first = render(w, rng)
        heat_per_obstacle = []
        h, _ = labels(w, first)
        for o in w.obstacles:
            c = int(round(math.atan2(o.east_m, o.north_m) / math.radians(SENSOR.increment_deg))) % 72
            heat_per_obstacle.append(bool(h[c]))
        worlds.append(w)
        images.append((to_cm(ranges), heat_per_obstacle))
    return worlds, images


def evaluate(model: str | None, samples: int = 2000, seed: int = 1001) -> dict:
    worlds, images = test_set(samples, seed)
    out = {"test_samples": samples, "test_seed": seed, "geometric": score(GeometricDetector(), worlds, images)}
    if model is not None:
        from .learned import LearnedDetector

        out["learned"] = score(LearnedDetector(model), worlds, images)
    return out


def main(argv=None) -> int:
    from .learned import MODEL

    p = argparse.ArgumentParser(prog="python -m fcuemu.tools.detector.evaluate", description=__doc__.split("\n")[0])
    p.add_argument("model", nargs="?", default=MODEL)
    p.add_argument("--samples", type=int, default=2000)
    p.add_argument("--seed", type=int, default=1001)
    a = p.parse_args(argv)
    print(json.dumps(evaluate(a.model, a.samples, a.seed), indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
