"""Seed 002's navigation (tools/avoidance.py): the geometric detector on the sim's own range images, the
boundary-point planner, the path follower."""

import math

import pytest

from fcuemu.sim.airframe import load_airframe
from fcuemu.sim.dynamics import rest_state
from fcuemu.sim.hilwire import obstacle_distance_fields
from fcuemu.sim.plant import Plant, PlantConfig
from fcuemu.sim.world import parse_world
from fcuemu.tools.avoidance import (Detection, GeometricDetector, PathFollower, Pose, merge, path_clearance_m,
                                    plan_path, scan_from_obstacle_distance)
from fcuemu.tools.mil import Wire
from pymavlink.dialects.v20 import common as mavlink


def _scan(obstacles, pos=(0.0, 0.0), yaw=0.0, **sensor):
    """OBSTACLE_DISTANCE as a client receives it, from the plant's ring at pos."""
    world = parse_world({"obstacles": obstacles, "range_sensor": {"max_range_m": 20.0, **sensor}})
    p = Plant(load_airframe("luukkonen"), PlantConfig(noise=False, world=world))
    x = rest_state((pos[0], pos[1], -3.0), yaw)
    x[-4:] = [p.airframe.hover_omega_rad_s()] * 4
    p.set_state(x)
    msg = Wire(mavlink.MAVLink_obstacle_distance_message)(*obstacle_distance_fields(p.sample_ranges(),
                                                                                     world.range_sensor))
    return scan_from_obstacle_distance(msg)


def cyl(n, e, r):
    return {"type": "cylinder", "center_ne_m": [n, e], "radius_m": r, "height_m": 8.0}


@pytest.mark.parametrize("n, e, r", [(8.0, 0.0, 1.0), (6.0, -3.0, 0.5), (-5.0, 4.0, 1.5), (12.0, 1.0, 2.0)])
def test_the_geometric_detector_finds_a_pillars_centre_and_radius(n, e, r):
    (d,) = GeometricDetector().detect(_scan([cyl(n, e, r)]), Pose(0.0, 0.0, 0.0))
    assert math.hypot(d.north_m - n, d.east_m - e) < 0.35 * r + 0.2
    assert d.radius_m == pytest.approx(r, rel=0.35)
    assert d.range_m == pytest.approx(math.hypot(n, e) - r, abs=0.05)


def test_it_works_in_the_world_frame_whatever_the_heading():
    (d,) = GeometricDetector().detect(_scan([cyl(8.0, 0.0, 1.0)], pos=(1.0, 2.0), yaw=1.0), Pose(1.0, 2.0, 1.0))
    assert math.hypot(d.north_m - 8.0, d.east_m) < 0.4


def test_an_obstacle_half_hidden_behind_a_nearer_one_is_left_for_later():
    found = GeometricDetector().detect(_scan([cyl(6.0, 0.5, 1.0), cyl(14.0, -1.5, 1.0)]), Pose(0.0, 0.0, 0.0))
    assert len(found) == 1 and found[0].north_m < 8.0
    # with both in full view, both
    found = GeometricDetector().detect(_scan([cyl(6.0, 3.0, 1.0), cyl(10.0, -4.0, 1.0)]), Pose(0.0, 0.0, 0.0))
    assert len(found) == 2


def test_a_forward_depth_sensor_leaves_an_obstacle_cut_by_its_view():
    scan = _scan([cyl(8.0, 0.0, 1.0), cyl(5.0, 5.2, 1.5)], fov_deg=90.0, sectors=18)
    found = GeometricDetector().detect(scan, Pose(0.0, 0.0, 0.0))
    assert [round(d.north_m) for d in found] == [8]


def test_the_plan_passes_each_obstacle_on_boundary_points_with_the_clearance():
    dets = [Detection(8.0, 0.4, 1.0), Detection(17.0, -0.5, 1.6)]
    path = plan_path((0.0, 0.0), (25.0, 0.0), dets, clearance_m=1.5)
    assert path[-1] == (25.0, 0.0) and len(path) == 5
    assert path_clearance_m((0.0, 0.0), path, dets) >= 1.5 - 1e-9
    assert path[0][1] < 0.0  # the pillar's centre is left of the line (east > 0): pass it on the right
    assert plan_path((0.0, 0.0), (25.0, 0.0), [Detection(8.0, 5.0, 1.0)], 1.5) == [(25.0, 0.0)]  # clear: straight


def test_merge_replaces_a_known_obstacle_by_a_nearer_view():
    known = merge([], [Detection(8.0, 0.0, 0.5)])
    known = merge(known, [Detection(8.2, 0.1, 1.0), Detection(20.0, 0.0, 1.0)])
    assert known == [Detection(8.2, 0.1, 1.0), Detection(20.0, 0.0, 1.0)]


def test_the_follower_moves_along_the_path_at_its_speed():
    f = PathFollower((0.0, 0.0), [(3.0, 0.0), (3.0, 4.0)], speed_m_s=1.0)
    assert f.length_m == 7.0
    (n, e), (vn, ve), done = f(1.5)
    assert (n, e, vn, ve, done) == (1.5, 0.0, 1.0, 0.0, False) and not f.on_last_leg(1.5)
    (n, e), (vn, ve), done = f(5.0)
    assert (n, e) == pytest.approx((3.0, 2.0)) and (vn, ve) == (0.0, 1.0) and f.on_last_leg(5.0)
    assert f(8.0) == ((3.0, 4.0), (0.0, 0.0), True)
