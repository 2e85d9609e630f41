"""The world: obstacle geometry, ray casting, the range sensor, collisions in the plant."""

import math
import re

import pytest

from fcuemu.sim.airframe import load_airframe
from fcuemu.sim.dynamics import rest_state
from fcuemu.sim.plant import Plant, PlantConfig
from fcuemu.sim.world import Box, Cylinder, RangeSensor, World, WorldError, load_world, parse_world

CYL = Cylinder(10.0, 0.0, 1.0, 8.0)
BOX = Box(0.0, 10.0, 2.0, 4.0, 6.0, math.radians(90.0))  # turned: 4 m along north, 2 m along east


def test_cylinder_signed_distance_outside_above_and_inside():
    assert CYL.distance_m(0.0, 0.0, 2.0) == pytest.approx(9.0)
    assert CYL.distance_m(10.0, 0.0, 11.0) == pytest.approx(3.0)  # above the top
    assert CYL.distance_m(10.0, 4.0, 12.0) == pytest.approx(5.0)  # off the top edge: 3 out, 4 up
    assert CYL.distance_m(10.0, 0.5, 2.0) == pytest.approx(-0.5)  # inside, nearest the wall


def test_box_signed_distance_follows_its_yaw():
    assert BOX.distance_m(0.0, 0.0, 1.0) == pytest.approx(9.0)    # west face at east 9
    assert BOX.distance_m(5.0, 10.0, 1.0) == pytest.approx(3.0)   # north face at north 2
    assert BOX.distance_m(0.0, 10.0, 1.0) == pytest.approx(-1.0)  # centre: 1 m from the top... and the sides
    assert BOX.distance_m(0.0, 10.0, 9.0) == pytest.approx(3.0)   # above its 6 m top


def test_rays_hit_the_near_wall_and_miss_above_or_beside():
    assert CYL.ray_m(0.0, 0.0, 2.0, 1.0, 0.0) == pytest.approx(9.0)
    assert CYL.ray_m(0.0, 0.0, 9.0, 1.0, 0.0) == math.inf          # above it
    assert CYL.ray_m(0.0, 0.0, 2.0, -1.0, 0.0) == math.inf         # behind
    assert CYL.ray_m(0.0, 1.5, 2.0, 1.0, 0.0) == math.inf          # beside
    assert BOX.ray_m(0.0, 0.0, 1.0, 0.0, 1.0) == pytest.approx(9.0)
    assert BOX.ray_m(5.0, 10.0, 1.0, -1.0, 0.0) == pytest.approx(3.0)
    w = World((CYL, BOX))
    assert w.ray_m(0.0, 0.0, 1.0, math.pi / 2) == pytest.approx(9.0)
    assert w.ray_m(0.0, 0.0, 1.0, 0.0) == pytest.approx(9.0)


def test_the_document_is_checked_key_by_key():
    with pytest.raises(WorldError, match=r"w: obstacles\[0\]\.radius: unknown key .*radius_m"):
        parse_world({"obstacles": [{"type": "cylinder", "center_ne_m": [1, 2], "radius": 1, "height_m": 2}]}, "w")
    with pytest.raises(WorldError, match=r"obstacles\[0\]\.type: unknown type 'cone'"):
        parse_world({"obstacles": [{"type": "cone"}]}, "w")
    with pytest.raises(WorldError, match=r"obstacles\[0\]\.radius_m: must be a number in \(0, 1000\]"):
        parse_world({"obstacles": [{"type": "cylinder", "center_ne_m": [1, 2], "radius_m": -1, "height_m": 2}]}, "w")
    with pytest.raises(WorldError, match=r"obstacles\[0\]\.size_m: must be a list of 3 numbers"):
        parse_world({"obstacles": [{"type": "box", "center_ne_m": [1, 2], "size_m": [1, 2]}]}, "w")
    with pytest.raises(WorldError, match=r"range_sensor\.sectors: must be an integer in \[1, 72\]"):
        parse_world({"range_sensor": {"sectors": 100}}, "w")
    with pytest.raises(WorldError, match=r"range_sensor\.min_range_m: must be below max_range_m"):
        parse_world({"range_sensor": {"min_range_m": 30, "max_range_m": 20}}, "w")
    with pytest.raises(WorldError, match=r"--world: not valid JSON"):
        load_world("{nope")
    w = parse_world(World((CYL, BOX), RangeSensor(fov_deg=90, sectors=9)).to_doc())
    assert w.obstacles[0] == CYL and w.obstacles[1].yaw_rad == pytest.approx(BOX.yaw_rad)
    assert w.range_sensor.increment_deg == 10.0 and w.range_sensor.angle_offset_deg == -40.0


def _plant(world, noise=False, seed=0, pos=(0.0, 0.0, -2.0), yaw=0.0):
    p = Plant(load_airframe("luukkonen"), PlantConfig(seed=seed, noise=noise, world=world))
    af = p.airframe
    x = rest_state(pos, yaw)
    x[-4:] = [af.hover_omega_rad_s()] * 4
    p.set_state(x)
    return p


def test_the_range_ring_sees_the_obstacle_in_the_heading():
    ring = RangeSensor(rate_hz=10, sectors=72, max_range_m=20.0, min_range_m=0.2)
    p = _plant(World((CYL,), ring))
    r = p.sample_ranges()
    assert len(r.distances_m) == 72
    assert r.distances_m[0] == pytest.approx(9.0)  # sector 0 is the nose: north
    assert r.distances_m[36] == math.inf           # behind: nothing within 20 m
    assert p.sample_ranges() is None               # 10 Hz: not due again at the same time
    east = _plant(World((CYL,), ring), yaw=math.pi / 2)
    assert east.sample_ranges().distances_m[72 - 18] == pytest.approx(9.0)  # the obstacle is 90 deg left


def test_range_noise_is_seeded_and_off_without_noise():
    ring = RangeSensor(noise_std_m=0.05)
    a = _plant(World((CYL,), ring), noise=True, seed=4).sample_ranges()
    b = _plant(World((CYL,), ring), noise=True, seed=4).sample_ranges()
    c = _plant(World((CYL,), ring), noise=True, seed=5).sample_ranges()
    assert a == b and a != c and abs(a.distances_m[0] - 9.0) < 0.3
    assert _plant(World((CYL,), ring), noise=False).sample_ranges().distances_m[0] == pytest.approx(9.0)


def test_flying_into_an_obstacle_is_a_collision_reported_once():
    p = _plant(World((CYL,)), pos=(7.5, 0.0, -2.0))
    assert p.clearance_m == pytest.approx(1.5 - 0.225) and not p.collision
    x = p.x
    x[3] = 2.0  # 2 m/s north, into the cylinder's wall at north 9
    p.set_state(x)
    p.set_rotor_speed_command([p.airframe.hover_omega_rad_s()] * 4)
    for _ in range(300):
        p.step(4000)
    assert p.collision and p.collisions == 1 and abs(p.clearance_m) < 1e-3
    # a plastic contact: put back on the wall, its speed into the wall gone
    assert p.x[0] == pytest.approx(9.0 - 0.225, abs=1e-3) and p.x[3] <= 1e-9
    (t_us, severity, text), = p.take_world_events()
    assert severity == 2 and re.fullmatch(r"Collision: obstacle 0 \(cylinder\) at 1\.\d m/s", text)
    assert 0 < t_us < p.time_us and p.take_world_events() == ()


def test_an_open_field_computes_nothing():
    p = _plant(None)
    assert p.sample_ranges() is None and p.clearance_m == math.inf and not p.collision
    p.step(4000)
    assert p.take_world_events() == ()


def test_a_snapshot_carries_the_world_the_contact_and_the_range_noise():
    from fcuemu.sim import snapshot as sim_snapshot

    ring = RangeSensor(noise_std_m=0.05)
    a = _plant(World((CYL,), ring), noise=True, seed=2, pos=(8.85, 0.0, -2.0))
    assert a.collision
    a.take_world_events()
    a.step(4000)
    part = sim_snapshot.capture(a, 1)
    b = _plant(World((CYL,), ring), noise=True, seed=2)
    sim_snapshot.restore(part, b, "test")
    assert b.collision and b.collisions == 1 and b.take_world_events() == ()
    for _ in range(30):
        a.step(4000)
        b.step(4000)
        assert a.sample_ranges() == b.sample_ranges()
