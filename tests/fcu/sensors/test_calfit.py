"""The calibration fits (fcu/sensors/calfit.py) on samples whose answer is known."""

import math

import pytest

from fcuemu.fcu.sensors import calfit


def test_level_offsets_undo_the_measured_tilt():
    roll, pitch = calfit.level_offsets(math.radians(2.0), math.radians(-1.5), (0.0, 0.0))
    assert roll == pytest.approx(2.0, abs=1e-9) and pitch == pytest.approx(-1.5, abs=1e-9)
    assert calfit.level_offsets(0.0, 0.0, (3.0, -2.0)) == pytest.approx((3.0, -2.0), abs=1e-9)


def test_mag_ellipsoid_finds_offsets_and_scales():
    center, axes = (0.1, -0.05, 0.2), (0.5, 0.4, 0.45)
    pts = []
    for i in range(12):
        for j in range(12):
            th, ph = math.pi * (i + 0.5) / 12, 2 * math.pi * j / 12
            u = (math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th))
            pts.append(tuple(c + a * x for c, a, x in zip(center, axes, u)))
    off, scales, rms = calfit.mag_ellipsoid(pts)
    assert off == pytest.approx(center, abs=1e-9) and rms < 1e-9
    radius = (axes[0] * axes[1] * axes[2]) ** (1 / 3)
    assert scales == pytest.approx(tuple(radius / a for a in axes), rel=1e-9)
    with pytest.raises(ValueError):
        calfit.mag_ellipsoid(pts[:5])
