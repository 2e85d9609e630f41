"""Seed 002's learned detector: the data the sim renders, the training script's network against its ONNX
export, the shipped model's accuracy on images it never saw, and the one-line message without onnxruntime."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from fcuemu.sim.world import Cylinder, World
from fcuemu.tools.avoidance import Pose
from fcuemu.tools.detector import DETECTORS
from fcuemu.tools.detector import data as D

pytest.importorskip("onnxruntime")


def test_a_pillar_in_full_view_is_labelled_at_its_centre_sector():
    w = World((Cylinder(0.0, 8.0, 1.0, 8.0),), D.SENSOR)  # due east
    ranges, first = D.render(w)
    heat, reg = D.labels(w, first, ranges)
    assert np.flatnonzero(heat).tolist() == [18]
    assert reg[:, 18] == pytest.approx([1.0, 1.0, 0.0], abs=1e-6)  # the centre 1 m beyond the 7 m measured
    assert ranges[18] == pytest.approx(7.0)
    x = D.features(D.to_cm(ranges), 2000)
    assert x.shape == (2, 72) and x[1].sum() == sum(math.isfinite(r) for r in ranges)


def test_one_hidden_in_part_is_not_labelled():
    w = World((Cylinder(5.0, 0.0, 1.0, 8.0), Cylinder(12.0, 1.0, 1.0, 8.0)), D.SENSOR)
    heat, _ = D.labels(w, D.render(w)[1])
    assert np.flatnonzero(heat).tolist() == [0]


def test_the_training_script_exports_the_network_it_trained(tmp_path):
    pytest.importorskip("onnx")
    from fcuemu.tools.detector import train as T
    from fcuemu.tools.detector.learned import _session

    X, H, R, _ = D.generate(200, 5)
    params = T.train(X, H, R, epochs=1, seed=5, log=lambda s: None)
    path = str(tmp_path / "m.onnx")
    T.export_onnx(params, path)
    onnx_out = _session(path).run(None, {"ranges": X[:1]})[0]
    assert np.max(np.abs(onnx_out - T.forward(params, X[:1]))) < 1e-4


@pytest.fixture(scope="module")
def shipped():
    from fcuemu.tools.detector.evaluate import evaluate
    from fcuemu.tools.detector.learned import MODEL

    return MODEL, evaluate(MODEL, samples=400, seed=77)


def test_the_shipped_model_is_small_and_its_accuracy_recorded(shipped):
    model, _ = shipped
    assert os.path.getsize(model) < 100_000
    rec = json.load(open(model.removesuffix(".onnx") + ".json"))
    assert rec["learned"]["recall"] >= 0.8 and rec["test_samples"] >= 1000


def test_the_shipped_model_finds_what_it_never_saw(shipped):
    _, rep = shipped
    learned, geometric = rep["learned"], rep["geometric"]
    assert learned["recall"] >= 0.8 and learned["precision"] >= 0.8
    assert learned["centre_error_m_median"] <= 0.35
    assert learned["radius_error_m_median"] <= 0.25
    assert geometric["recall"] >= 0.8  # the baseline, measured on the same images


def test_it_is_a_detector_like_the_geometric_one():
    from fcuemu.tools.avoidance import scan_from_obstacle_distance
    from types import SimpleNamespace

    w = World((Cylinder(8.0, 0.5, 1.0, 8.0),), D.SENSOR)
    cm = D.to_cm(D.render(w)[0])
    scan = scan_from_obstacle_distance(SimpleNamespace(distances=list(cm), increment=5, increment_f=5.0,
                                                       angle_offset=0.0, max_distance=2000))
    (d,) = DETECTORS["learned"]().detect(scan, Pose(1.0, 2.0, math.pi / 2))  # turned east, 1 N 2 E
    # the pillar is 8 m ahead, 0.5 m right of the nose: in the world 8 east, 0.5 south of the vehicle
    assert math.hypot(d.north_m - 0.5, d.east_m - 10.0) < 0.5 and d.radius_m == pytest.approx(1.0, abs=0.4)


def test_without_onnxruntime_one_line_says_what_to_install():
    code = ("import sys; sys.modules['onnxruntime'] = None\n"
            "from fcuemu.iolib.argtypes import InputError\n"
            "from fcuemu.tools.detector import DETECTORS\n"
            "try:\n    DETECTORS['learned']()\nexcept InputError as e:\n    print(e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == "the learned detector needs onnxruntime: pip install 'fcuemu[learned]'"


def test_seed002_avoidance_flies_with_the_learned_detector_too(tmp_path):
    from fcuemu.tools.scenario.assertions import evaluate, signals
    from fcuemu.tools.scenario.drivers import MilDriver
    from fcuemu.tools.scenario.format import BUILTIN_DIR, load
    from fcuemu.tools.scenario.runner import ScenarioRunner

    text = open(os.path.join(BUILTIN_DIR, "seed002-avoidance.toml"), encoding="utf-8").read()
    path = tmp_path / "learned.toml"
    path.write_text(text.replace('clearance_m = 1.5\n', 'clearance_m = 1.5\ndetector = "learned"\n'))
    sc = load(str(path))
    runner = ScenarioRunner(sc, MilDriver(sc))
    sig = signals(runner.run())
    results = [evaluate(a, sig) for a in sc.assertions]
    assert all(r.passed for r in results), [r.message for r in results if not r.passed]
    assert len(runner.detections[-1][1]) == 2
