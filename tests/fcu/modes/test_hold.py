"""AUTO.LOITER (Hold): holds where it stops; DO_REPOSITION flies a straight leg and holds there."""

import math

import pytest

from fcuemu.fcu.modes.hold import Hold


def test_at_rest_it_holds_the_current_point_and_heading(ctx):
    ctx.place((3.0, -2.0, -10.0), yaw=0.7)
    m = Hold(ctx.ctx)
    m.enter(0)
    sp = m.update(20_000, 0.02)
    assert sp.pos_ned_m == (3.0, -2.0, -10.0) and sp.vel_ned_m_s == (0.0, 0.0, 0.0) and sp.yaw_rad == 0.7


def test_moving_it_brakes_to_where_a_constant_deceleration_stops_it(ctx):
    a = ctx.params["MPC_ACC_HOR"]
    ctx.place((0.0, 0.0, -10.0), vel=(4.0, -2.0, 0.0))
    m = Hold(ctx.ctx)
    m.enter(0)
    assert m.target == pytest.approx((16.0 / (2 * a), -4.0 / (2 * a), -10.0))
    sp = ctx.fly(m, 10.0)
    assert sp.pos_ned_m == pytest.approx(m.target)


def test_reposition_flies_to_the_target_at_the_given_speed_and_heading(ctx):
    ctx.place((0.0, 0.0, -10.0))
    m = Hold(ctx.ctx)
    m.enter(0)
    assert m.repositions
    m.reposition((20.0, 0.0, -12.0), math.pi / 2, 2.0)
    first = m.update(20_000, 0.02)
    assert first.yaw_rad == pytest.approx(math.pi / 2)
    speeds = []
    for _ in range(400):
        sp = m.update(0, 0.02)
        speeds.append(math.hypot(*sp.vel_ned_m_s[:2]))
    assert max(speeds) == pytest.approx(2.0, abs=0.01)  # the given speed, not the cruise speed
    sp = ctx.fly(m, 20.0)
    assert sp.pos_ned_m == pytest.approx((20.0, 0.0, -12.0))
