"""AUTO.LAND: descend at MPC_LAND_SPEED over the point where it began, even without a position."""

import math

from fcuemu.fcu.modes.land import Land


def test_descends_over_the_entry_point_at_the_land_speed(ctx):
    ctx.place((5.0, -1.0, -8.0), yaw=1.0)
    m = Land(ctx.ctx)
    m.enter(0)
    assert ctx.events == ["Landing"]
    sp = m.update(20_000, 0.02)
    assert sp.pos_ned_m[:2] == (5.0, -1.0) and math.isnan(sp.pos_ned_m[2])
    assert sp.vel_ned_m_s == (0.0, 0.0, ctx.params["MPC_LAND_SPEED"]) and sp.yaw_rad == 1.0
    assert m.landing and m.idles_on_touchdown and m.disarms_when_landed and not m.needs_local


def test_without_a_position_it_levels_and_descends(ctx):
    ctx.place((5.0, -1.0, -8.0), local=False)
    m = Land(ctx.ctx)
    m.enter(0)
    sp = m.update(20_000, 0.02)
    assert all(math.isnan(v) for v in sp.pos_ned_m)
    assert math.isnan(sp.vel_ned_m_s[0]) and sp.vel_ned_m_s[2] == ctx.params["MPC_LAND_SPEED"]
    assert sp.acc_ned_m_s2[:2] == (0.0, 0.0)  # level: no horizontal acceleration asked


def test_losing_the_position_while_landing_switches_to_the_level_descent(ctx):
    ctx.place((5.0, -1.0, -8.0))
    m = Land(ctx.ctx)
    m.enter(0)
    ctx.place((5.0, -1.0, -7.0), local=False)
    assert all(math.isnan(v) for v in m.update(20_000, 0.02).pos_ned_m)
