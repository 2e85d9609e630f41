"""Build the shipped model: train on sim-rendered range images, export ONNX, measure its accuracy on images
it never saw (beside the geometric detector's) and record it in the .json beside the model.

    python -m fcuemu.tools.detector.build --samples 12000 --epochs 20 --out tools/detector/range_detector.onnx
"""

from __future__ import annotations

import argparse
import json

from .data import SENSOR
from .evaluate import evaluate
from .train import train_and_export


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m fcuemu.tools.detector.build", description=__doc__.split("\n")[0])
    p.add_argument("--samples", type=int, default=12000)
    p.add_argument("--epochs", type=int, default=20)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--test-samples", type=int, default=2000)
    p.add_argument("--out", required=True, help="the .onnx file; its accuracy goes beside it as .json")
    a = p.parse_args(argv)
    train_and_export(a.samples, a.epochs, a.seed, a.out)
    report = evaluate(a.out, a.test_samples, seed=a.seed + 1000)
    report.update(train_samples=a.samples, epochs=a.epochs, seed=a.seed, sensor={
        "sectors": SENSOR.sectors, "fov_deg": SENSOR.fov_deg, "max_range_m": SENSOR.max_range_m,
        "noise_std_m": SENSOR.noise_std_m})
    with open(a.out.removesuffix(".onnx") + ".json", "w", encoding="utf-8") as f:
        json.dump(report, f, indent=1, sort_keys=True)
        f.write("\n")
    print(json.dumps(report, indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
