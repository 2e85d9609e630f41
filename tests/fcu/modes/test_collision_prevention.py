"""PX4's collision prevention in position mode: the sticks' velocity limited by the range sensor's sectors."""

import math

import numpy as np
import pytest

from fcuemu.fcu.modes.collision_prevention import UNKNOWN, CollisionPrevention, max_speed_from_distance
from fcuemu.fcu.modes.posctl import Posctl
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.topics import ManualControl, ObstacleDistance


def _ring(t_us, dist_m=None, sectors=72, fov=360.0, max_cm=2000, wall=range(-3, 4)):
    """A ring with an obstacle at dist_m in the sectors `wall` (indices from the nose), nothing elsewhere."""
    inc = fov / sectors
    d = [UNKNOWN] * 72
    for i in range(sectors):
        d[i] = max_cm + 1
    if dist_m is not None:
        for i in wall:
            d[i % sectors] = int(round(dist_m * 100))
    offset = 0.0 if fov >= 360 else -fov / 2 + inc / 2
    return ObstacleDistance(t_us, 0, tuple(d), inc, 20, max_cm, offset, 12)


def _params(**kw):
    p = ParamRegistry()
    for k, v in kw.items():
        p.set(k, v)
    return p


def test_the_parameters_are_px4s():
    p = ParamRegistry()
    values = (p["CP_DIST"], p["CP_DELAY"], p["CP_GUIDE_ANG"], p["CP_GO_NO_DATA"], p["MPC_JERK_MAX"])
    assert values == pytest.approx((-1.0, 0.4, 30.0, 0, 8.0)) and p.defs["CP_GO_NO_DATA"].type == "INT32"
    d = p.defs
    assert (d["CP_DIST"].min, d["CP_DIST"].max, d["CP_DELAY"].max, d["CP_GUIDE_ANG"].max) == (-1.0, 15.0, 1.0, 90.0)


def test_the_braking_curve_is_px4s():
    # 0.5 (-b + sqrt(b^2 + 8 a d)), b = 4 a^2 / j
    assert max_speed_from_distance(8.0, 3.0, 0.0) == 0.0
    b = 4 * 9 / 8.0
    assert max_speed_from_distance(8.0, 3.0, 2.0) == pytest.approx(0.5 * (-b + math.sqrt(b * b + 48.0)))


def test_off_by_default_and_free_space_changes_nothing():
    cp = CollisionPrevention()
    cp.update_map(_ring(0, 3.0), 0)
    assert cp.limit((5.0, 0.0), (0.0, 0.0), 0.0, 0, _params()) == (5.0, 0.0)  # CP_DIST -1
    cp = CollisionPrevention()
    cp.update_map(_ring(0), 0)
    assert cp.limit((5.0, 0.0), (0.0, 0.0), 0.0, 0, _params(CP_DIST=2.0)) == pytest.approx((5.0, 0.0))


def test_an_obstacle_ahead_limits_the_speed_towards_it_and_stops_at_cp_dist():
    p = _params(CP_DIST=2.0, CP_GUIDE_ANG=0.0)
    cp = CollisionPrevention()
    cp.update_map(_ring(0, 5.0), 0)
    vn, ve = cp.limit((10.0, 0.0), (0.0, 0.0), 0.0, 0, p)
    stop = 5.0 - 2.0
    expect = min(p["MPC_XY_P"] * stop, max_speed_from_distance(8.0, p["MPC_ACC_HOR"], stop))
    assert vn == pytest.approx(expect, rel=1e-6) and ve == pytest.approx(0.0, abs=1e-9) and cp.limited
    # moving towards it already: the distance flown in CP_DELAY is not there to brake in
    vn2, _ = cp.limit((10.0, 0.0), (2.0, 0.0), 0.0, 0, p)
    assert vn2 < vn
    cp.update_map(_ring(100_000, 2.0), 100_000)
    assert cp.limit((10.0, 0.0), (0.0, 0.0), 0.0, 100_000, p) == pytest.approx((0.0, 0.0), abs=1e-9)
    # a wall 30 deg wide: moving sideways is limited too, by the bins on that side (within 90 deg)
    assert cp.limit((0.0, 3.0), (0.0, 0.0), 0.0, 100_000, p) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert cp.limit((0.0, -3.0), (0.0, 0.0), 0.0, 100_000, p) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert cp.limit((-3.0, 0.0), (0.0, 0.0), 0.0, 100_000, p) == pytest.approx((-3.0, 0.0))  # away: free
    cp.update_map(_ring(200_000, 2.0, wall=[0]), 200_000)  # a post straight ahead: sideways past it is free
    assert cp.limit((0.0, 3.0), (0.0, 0.0), 0.0, 200_000, p) == pytest.approx((0.0, 3.0))


def test_the_ring_turns_with_the_heading():
    p = _params(CP_DIST=2.0, CP_GUIDE_ANG=0.0)
    cp = CollisionPrevention()
    cp.update_map(_ring(0, 2.5, wall=[0]), 0)  # ahead of the nose, which points east
    assert cp.limit((0.0, 4.0), (0.0, 0.0), math.pi / 2, 0, p)[1] < 1.0
    assert cp.limit((4.0, 0.0), (0.0, 0.0), math.pi / 2, 0, p) == pytest.approx((4.0, 0.0))


def test_guidance_turns_the_setpoint_towards_free_space_within_cp_guide_ang():
    p = _params(CP_DIST=1.0, CP_GUIDE_ANG=30.0)
    cp = CollisionPrevention()
    cp.update_map(_ring(0, 3.0, wall=range(-4, 2)), 0)  # blocked ahead and left, free from 10 deg right
    vn, ve = cp.limit((4.0, 0.0), (0.0, 0.0), 0.0, 0, p)
    angle = math.degrees(math.atan2(ve, vn))
    assert 5.0 <= angle <= 30.0  # turned into the free bins (speed limited by the wall's bins within 90 deg)
    assert cp.distances[int(angle // 5)] == 2001 and 0.0 < math.hypot(vn, ve) < 4.0
    p.set("CP_GUIDE_ANG", 0.0)
    vn, ve = cp.limit((4.0, 0.0), (0.0, 0.0), 0.0, 0, p)
    assert ve == pytest.approx(0.0, abs=1e-9)  # no guidance: straight on


def test_no_data_stops_and_cp_go_no_data_allows_outside_the_sensors_view():
    p = _params(CP_DIST=2.0, CP_GUIDE_ANG=0.0)
    cp = CollisionPrevention()
    assert cp.limit((3.0, 0.0), (0.0, 0.0), 0.0, 0, p) == (0.0, 0.0)  # never any data: no movement
    cp.update_map(_ring(0, sectors=9, fov=90.0), 0)  # a forward depth sensor
    assert cp.limit((-3.0, 0.0), (0.0, 0.0), 0.0, 0, p) == (0.0, 0.0)  # behind: no data there
    p.set("CP_GO_NO_DATA", 1)
    assert cp.limit((-3.0, 0.0), (0.0, 0.0), 0.0, 0, p) == pytest.approx((-3.0, 0.0))
    assert cp.limit((3.0, 0.0), (0.0, 0.0), 0.0, 0, p) == pytest.approx((3.0, 0.0))
    assert cp.limit((3.0, 0.0), (0.0, 0.0), 0.0, 600_000, p) == (0.0, 0.0)  # stale after 0.5 s


def test_position_mode_applies_it_to_the_sticks(ctx):
    ctx.place((0.0, 0.0, -3.0))
    ctx.params.set("CP_DIST", 2.0)
    m = Posctl(ctx.ctx)
    m.enter(0)
    ctx.bus.manual_control = ManualControl(0, 1.0, 0.0, 0.5, 0.0)
    ctx.bus.obstacle_distance = _ring(0, 2.0)
    sp = m.update(20_000, 0.02)
    assert sp.vel_ned_m_s[:2] == pytest.approx((0.0, 0.0), abs=1e-9)


def _posctl_flight(cp_dist):
    from fcuemu.sim.world import parse_world
    from fcuemu.tools.mil import MilVehicle
    from pymavlink.dialects.v20 import common as mavlink

    world = parse_world({"obstacles": [{"type": "box", "center_ne_m": [12.0, 0.0], "size_m": [1.0, 10.0, 8.0]}],
                         "range_sensor": {"rate_hz": 10.0, "sectors": 72, "max_range_m": 15.0}})
    v = MilVehicle("luukkonen", seed=1, params={"CP_DIST": cp_dist, "MPC_VEL_MANUAL": 4.0}, world=world)
    v.run_to(1_000_000)
    assert v.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
    v.params.set("MIS_TAKEOFF_ALT", 3.0)
    assert v.command(mavlink.MAV_CMD_NAV_TAKEOFF) == 0
    v.run_to(9_000_000)
    for k in range(150):  # full forward stick, north, for 15 s
        v.fw.set_manual(ManualControl(v.fw.time_us, 1.0, 0.0, 0.5, 0.0))
        v.run_to(v.time_us + 100_000)
        if k == 2:
            assert v.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 3, 0) == 0
    sim, _ = v.arrays()
    return v, sim


def test_mil_position_mode_stops_short_of_a_wall_with_cp_and_hits_it_without():
    v, sim = _posctl_flight(2.0)
    assert v.fw.commander.mode.name == "POSCTL"
    assert not np.any(sim["collision"]) and v.plant.collisions == 0
    front = 12.0 - 0.5
    gap = front - np.max(sim["x"])  # the sensor's distance to the wall at the closest (CP_DIST = 2)
    assert 1.2 < gap < 2.5 and abs(sim["vx"][-1]) < 0.05  # stopped short of it, and stays
    _, free = _posctl_flight(-1.0)
    assert np.any(free["collision"])
