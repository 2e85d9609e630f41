"""AUTO.RTL: climb to RTL_RETURN_ALT above home, fly home at cruise speed, land there."""

import pytest

from fcuemu.fcu.modes.rtl import Rtl


def test_climbs_returns_and_lands_at_home(ctx):
    ret = ctx.params["RTL_RETURN_ALT"]
    ctx.place((30.0, 40.0, -5.0))
    m = Rtl(ctx.ctx)
    m.enter(0)
    assert m.phase == "climb" and m.return_z == -ret and not m.landing
    ctx.fly(m, 60.0)
    assert m.phase == "land" and m.landing
    sp = m.update(0, 0.02)
    assert sp.pos_ned_m[:2] == (0.0, 0.0) and sp.vel_ned_m_s[2] == ctx.params["MPC_LAND_SPEED"]


def test_above_the_return_altitude_it_flies_home_at_its_height(ctx):
    ctx.place((30.0, 0.0, -80.0))
    m = Rtl(ctx.ctx)
    m.enter(0)
    assert m.return_z == -80.0
    ctx.fly(m, 2.0)
    assert m.phase == "return"  # nothing to climb


def test_the_return_leg_flies_at_the_cruise_speed(ctx):
    ctx.ctx.cruise.set(3.0)
    ctx.place((100.0, 0.0, -ctx.params["RTL_RETURN_ALT"]))
    m = Rtl(ctx.ctx)
    m.enter(0)
    ctx.fly(m, 0.2)
    sp = ctx.fly(m, 10.0)
    assert m.phase == "return" and abs(sp.vel_ned_m_s[0]) == pytest.approx(3.0, abs=1e-6)


def _rally(ctx, points_ne_alt):
    from fcuemu.fcu.estimator.geo import MapProjection
    from fcuemu.fcu.mission import rally, store

    from .conftest import HOME

    proj = MapProjection(HOME[0], HOME[1])
    items = []
    for i, (n, e, alt) in enumerate(points_ne_alt):
        lat, lon = proj.reproject(n, e)
        items.append(store.MissionItem(i, store.FRAME_GLOBAL_RELATIVE_ALT_INT, rally.RALLY_POINT, 0, 0, 0, 0,
                                       int(round(lat * 1e7)), int(round(lon * 1e7)), alt))
    ctx.rally.replace(items)


def test_rtl_type_0_returns_to_the_closest_of_home_and_the_rally_points(ctx):
    _rally(ctx, [(100.0, 0.0, 0.0), (-200.0, 0.0, 5.0)])
    ctx.place((90.0, 10.0, -20.0))
    m = Rtl(ctx.ctx)
    m.enter(0)
    assert ctx.events[-1] == "RTL: returning to rally point 0"
    assert m.destination == pytest.approx((100.0, 0.0, 0.0), abs=0.01)
    ctx.place((-150.0, 0.0, -20.0))
    m.enter(0)
    assert ctx.events[-1] == "RTL: returning to rally point 1" and m.destination[2] == pytest.approx(-5.0, abs=0.01)
    assert m.return_z == pytest.approx(-5.0 - ctx.params["RTL_RETURN_ALT"], abs=0.01)  # above the destination
    ctx.place((10.0, 0.0, -20.0))
    m.enter(0)
    assert ctx.events[-1] == "RTL: returning to home"
    ctx.fly(m, 120.0)
    assert m.phase == "land" and m.xy == (0.0, 0.0)


def test_rtl_type_1_prefers_rally_points_and_the_mission_landing_over_a_closer_home(ctx):
    ctx.params.set("RTL_TYPE", 1)
    _rally(ctx, [(300.0, 0.0, 0.0)])
    ctx.place((10.0, 0.0, -20.0))
    m = Rtl(ctx.ctx)
    m.enter(0)
    assert ctx.events[-1] == "RTL: returning to rally point 0"
    ctx.rally.clear()
    m.enter(0)
    assert ctx.events[-1] == "RTL: returning to home"  # nothing else: home
