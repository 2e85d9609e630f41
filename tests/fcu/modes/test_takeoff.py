"""AUTO.TAKEOFF: a vertical climb to MIS_TAKEOFF_ALT (or the commanded altitude), then Hold."""

import pytest

from fcuemu.fcu.modes.takeoff import Takeoff

from .conftest import HOME


def test_climbs_straight_up_to_the_takeoff_altitude_then_completes_into_hold(ctx):
    ctx.place((1.0, 2.0, 0.0), yaw=0.3, landed=True)
    m = Takeoff(ctx.ctx)
    m.enter(0)
    alt = ctx.params["MIS_TAKEOFF_ALT"]
    assert m.target == pytest.approx((1.0, 2.0, -alt))
    assert ctx.events == [f"Takeoff to {alt:.1f} m above home"]
    sp = m.update(20_000, 0.02)
    assert sp.pos_ned_m[:2] == (1.0, 2.0) and sp.vel_ned_m_s[2] < 0 and sp.yaw_rad == 0.3
    assert not m.completed
    ctx.fly(m, 30.0)
    assert m.completed and m.then == "AUTO.LOITER" and m.completed_text


def test_a_commanded_altitude_is_amsl_and_used_once(ctx):
    ctx.place((0.0, 0.0, 0.0), landed=True)
    m = Takeoff(ctx.ctx)
    m.target_alt_amsl_m = HOME[2] + 12.0
    m.enter(0)
    assert m.target[2] == pytest.approx(-12.0)
    m.enter(0)  # the next takeoff without a commanded altitude: MIS_TAKEOFF_ALT again
    assert m.target[2] == pytest.approx(-ctx.params["MIS_TAKEOFF_ALT"])


def test_a_target_below_the_vehicle_never_descends(ctx):
    ctx.place((0.0, 0.0, -20.0))
    m = Takeoff(ctx.ctx)
    m.enter(0)
    assert m.target[2] == -20.0


def test_a_commanded_altitude_below_mis_takeoff_alt_is_raised_to_it(ctx):
    ctx.place((0.0, 0.0, 0.0), landed=True)
    m = Takeoff(ctx.ctx)
    m.target_alt_amsl_m = HOME[2] - 30.0  # below home: a takeoff into the ground, as asked
    m.enter(0)
    alt = ctx.params["MIS_TAKEOFF_ALT"]
    assert m.target[2] == pytest.approx(-alt)
    assert f"Using minimum takeoff altitude: {alt:.2f} m" in ctx.events
