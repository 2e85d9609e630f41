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
