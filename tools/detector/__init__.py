"""Seed 002's learned detector: range images the sim renders (data.py), a small 1-D convolutional network
trained on them (train.py, numpy, exported as ONNX), and its inference through onnxruntime (learned.py, the
`learned` extra). The shipped model is range_detector.onnx; its measured accuracy is in range_detector.json."""

from ..avoidance import GeometricDetector


def _learned():
    from .learned import LearnedDetector  # onnxruntime: the `learned` extra

    return LearnedDetector()


DETECTORS = {"geometric": GeometricDetector, "learned": _learned}  # name -> a new Detector
