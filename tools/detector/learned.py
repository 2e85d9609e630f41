"""The learned detector (tools/avoidance.py's Detector interface) on onnxruntime: the `learned` extra.

    det = LearnedDetector()                  # the shipped range_detector.onnx
    found = det.detect(scan, pose)           # [Detection], as GeometricDetector gives them

It takes the 72-sector, 5-degree ring the network was trained on (OBSTACLE_DISTANCE of the sim's ring);
a centre logit above 0 at a local maximum is an obstacle; its radius, its centre's distance beyond the
range measured in that sector and its bearing offset are the other three heads.
"""

from __future__ import annotations

import math
import os

import numpy as np

from fcuemu.iolib.argtypes import InputError

from ..avoidance import Detection, Pose, RangeScan
from .data import N, features
from .train import SCALE

MODEL = os.path.join(os.path.dirname(__file__), "range_detector.onnx")


def _session(path: str):
    try:
        import onnxruntime as ort
    except ImportError:
        raise InputError("the learned detector needs onnxruntime: pip install 'fcuemu[learned]'") from None
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    return ort.InferenceSession(path, opts, providers=["CPUExecutionProvider"])


class LearnedDetector:
    def __init__(self, model: str = MODEL, threshold: float = 0.0):
        self.session = _session(model)
        self.threshold = threshold

    def heads(self, scan: RangeScan) -> np.ndarray:
        if len(scan.ranges_m) != N or abs(scan.increment_rad - 2 * math.pi / N) > 1e-6:
            raise ValueError(f"the learned detector takes a full {N}-sector ring (got {len(scan.ranges_m)} sectors)")
        max_cm = int(round(scan.max_range_m * 100))
        order = np.argsort([a % (2 * math.pi) for a in scan.angles_rad])  # sector 0 at the nose
        cm = np.array([max_cm + 1 if not math.isfinite(scan.ranges_m[i]) else int(round(scan.ranges_m[i] * 100))
                       for i in order])
        x = features(cm, max_cm)[None].astype(np.float32)
        return self.session.run(None, {"ranges": x})[0][0]

    def detect(self, scan: RangeScan, pose: Pose) -> list[Detection]:
        if not scan.ranges_m:
            return []
        out = self.heads(scan)
        order = sorted(range(N), key=lambda i: scan.angles_rad[i] % (2 * math.pi))
        seen = [scan.ranges_m[i] for i in order]
        logit = out[0]
        inc = 2 * math.pi / N
        found = []
        for k in range(N):
            if logit[k] > self.threshold and logit[k] >= logit[(k - 1) % N] and logit[k] >= logit[(k + 1) % N]:
                r, beyond, off = (float(v) for v in out[1:, k] * SCALE)
                r = max(0.05, r)
                d = (seen[k] if math.isfinite(seen[k]) else 0.0) + beyond
                b = pose.yaw_rad + (k + off) * inc
                found.append(Detection(pose.north_m + d * math.cos(b), pose.east_m + d * math.sin(b), r, max(0.0, d - r)))
        return found
