"""Azimuthal equidistant projection: round trips, exact great-circle distances and bearings."""

import math
import random

import pytest

from fcuemu.fcu.estimator.geo import EARTH_RADIUS_M, MapProjection


def great_circle(lat1, lon1, lat2, lon2):
    """Haversine distance (m) and initial bearing (rad) on the same sphere."""
    p1, p2, dl = math.radians(lat1), math.radians(lat2), math.radians(lon2 - lon1)
    a = math.sin((p2 - p1) / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    d = 2 * EARTH_RADIUS_M * math.asin(math.sqrt(a))
    b = math.atan2(math.sin(dl) * math.cos(p2),
                   math.cos(p1) * math.sin(p2) - math.sin(p1) * math.cos(p2) * math.cos(dl))
    return d, b


@pytest.mark.parametrize("lat0,lon0", [(47.397742, 8.545594), (0.0, 0.0), (-33.9, 151.2),
                                       (78.2, 15.6), (10.0, 179.99)])
def test_round_trip(lat0, lon0):
    proj = MapProjection(lat0, lon0)
    rng = random.Random(7)
    for _ in range(300):
        n, e = rng.uniform(-50e3, 50e3), rng.uniform(-50e3, 50e3)
        lat, lon = proj.reproject(n, e)
        assert -180.0 <= lon <= 180.0
        n2, e2 = proj.project(lat, lon)
        assert abs(n2 - n) < 1e-6 and abs(e2 - e) < 1e-6


def test_reference_is_origin_and_small_offsets_are_precise():
    proj = MapProjection(47.397742, 8.545594)
    assert proj.project(47.397742, 8.545594) == (0.0, 0.0)
    assert proj.reproject(0.0, 0.0) == (47.397742, 8.545594)
    # 1e-7 deg (the HIL_GPS resolution) north: 1.11 cm, to a micrometre
    n, e = proj.project(47.397742 + 1e-7, 8.545594)
    assert n == pytest.approx(EARTH_RADIUS_M * math.radians(1e-7), abs=1e-6)
    assert abs(e) < 1e-6


def test_one_degree_of_latitude():
    n, e = MapProjection(0.0, 0.0).project(1.0, 0.0)
    assert n == pytest.approx(111194.9266, abs=1e-3)  # 6371 km * pi / 180
    assert abs(e) < 1e-6
    # at 60 deg one degree of longitude is not 55.6 km east: it is a great circle, bending north
    n, e = MapProjection(60.0, 0.0).project(60.0, 1.0)
    assert math.hypot(n, e) == pytest.approx(great_circle(60.0, 0.0, 60.0, 1.0)[0], rel=1e-12)
    assert n > 0.0


@pytest.mark.parametrize("lat0,lon0", [(47.397742, 8.545594), (-45.0, -70.0), (85.0, 0.0)])
def test_distance_and_bearing_from_reference_are_exact(lat0, lon0):
    proj = MapProjection(lat0, lon0)
    rng = random.Random(3)
    for _ in range(200):
        lat = lat0 + rng.uniform(-2.0, 2.0)
        lon = lon0 + rng.uniform(-2.0, 2.0)
        lat = max(-89.9, min(89.9, lat))
        n, e = proj.project(lat, lon)
        d, b = great_circle(lat0, lon0, lat, lon)
        assert math.hypot(n, e) == pytest.approx(d, rel=1e-9, abs=1e-6)
        if d > 1.0:
            assert abs(math.atan2(e, n) - b) < 1e-9


def test_across_the_antimeridian():
    proj = MapProjection(10.0, 179.999)
    lat, lon = proj.reproject(0.0, 500.0)
    assert lon < -179.99
    n, e = proj.project(lat, lon)
    assert abs(n) < 1e-6 and e == pytest.approx(500.0, abs=1e-6)
