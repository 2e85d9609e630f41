"""AUTO.MISSION: item by item, progress in the mission store, a vertical climb first when started on the ground."""

import math

import pytest

from fcuemu.fcu.estimator.geo import MapProjection
from fcuemu.fcu.mission import store as ms
from fcuemu.fcu.modes.mission import Mission

from .conftest import HOME

NAN = math.nan


def _wp(seq, north, east, rel_alt, command=ms.NAV_WAYPOINT, p1=0.0, p2=0.0):
    lat, lon = MapProjection(HOME[0], HOME[1]).reproject(north, east)
    return ms.MissionItem(seq, ms.FRAME_GLOBAL_RELATIVE_ALT_INT, command, p1, p2, 0.0, NAN,
                          int(round(lat * 1e7)), int(round(lon * 1e7)), rel_alt)


def test_started_on_the_ground_it_climbs_then_flies_each_waypoint_and_holds_at_the_end(ctx):
    ctx.mission.replace([_wp(0, 20.0, 0.0, 10.0), _wp(1, 20.0, 20.0, 10.0)])
    ctx.place((0.0, 0.0, 0.0), landed=True)
    m = Mission(ctx.ctx)
    m.enter(0)
    assert m.phase == "takeoff" and "Mission: taking off first" in ctx.events
    assert m.target == pytest.approx((0.0, 0.0, -10.0))
    ctx.place((0.0, 0.0, 0.0), landed=False)
    ctx.fly(m, 10.0)
    assert m.phase == "fly" and ctx.mission.current == 0
    ctx.fly(m, 60.0)
    assert ctx.mission.state == ms.STATE_COMPLETE and m.phase == "done"
    assert ctx.mission.reached == [0, 1] and "Mission finished, holding" in ctx.events
    sp = m.update(0, 0.02)
    assert sp.pos_ned_m == pytest.approx((20.0, 20.0, -10.0), abs=0.05)


def test_a_speed_item_changes_the_cruise_speed_of_the_next_leg(ctx):
    speed_item = ms.MissionItem(1, ms.FRAME_MISSION, ms.DO_CHANGE_SPEED, 1.0, 2.5, -1.0, 0.0, 0, 0, 0.0)
    ctx.mission.replace([_wp(0, 0.0, 0.0, 10.0), speed_item, _wp(2, 100.0, 0.0, 10.0)])
    ctx.place((0.0, 0.0, -10.0))
    m = Mission(ctx.ctx)
    m.enter(0)
    ctx.fly(m, 2.0)
    assert ctx.mission.current == 2 and ctx.ctx.cruise.get() == 2.5
    sp = ctx.fly(m, 10.0)
    assert sp.vel_ned_m_s[0] == pytest.approx(2.5, abs=1e-6)


def test_a_land_item_descends_and_the_landing_completes_the_mission(ctx):
    ctx.mission.replace([_wp(0, 10.0, 0.0, 5.0, ms.NAV_LAND)])
    ctx.place((0.0, 0.0, -5.0))
    m = Mission(ctx.ctx)
    m.enter(0)
    ctx.fly(m, 20.0)
    assert m.phase == "land" and m.landing and m.idles_on_touchdown
    m.on_landed(0)
    assert ctx.mission.state == ms.STATE_COMPLETE and m.phase == "done" and not m.landing


def test_a_new_mission_in_flight_restarts_from_its_first_item(ctx):
    ctx.mission.replace([_wp(0, 50.0, 0.0, 10.0), _wp(1, 60.0, 0.0, 10.0)])
    ctx.place((0.0, 0.0, -10.0))
    m = Mission(ctx.ctx)
    m.enter(0)
    ctx.fly(m, 1.0)
    ctx.mission.replace([_wp(0, 0.0, 30.0, 10.0)])
    ctx.fly(m, 30.0)
    assert m.phase == "done" and ctx.mission.reached == [0]


def test_leaving_pauses_the_mission(ctx):
    ctx.mission.replace([_wp(0, 50.0, 0.0, 10.0)])
    ctx.place((0.0, 0.0, -10.0))
    m = Mission(ctx.ctx)
    m.enter(0)
    assert ctx.mission.state == ms.STATE_ACTIVE
    m.exit(0)
    assert ctx.mission.state == ms.STATE_PAUSED
    assert m.needs_mission and m.needs_global
