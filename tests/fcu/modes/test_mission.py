"""AUTO.MISSION: item by item, progress in the mission store, a vertical climb first when started on the ground."""

import dataclasses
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


def _item(seq, command, p1=NAN, p2=NAN, frame=ms.FRAME_MISSION, autocontinue=1):
    return ms.MissionItem(seq, frame, command, p1, p2, NAN, NAN, 0, 0, 0.0, autocontinue)


def test_a_return_to_launch_item_completes_the_mission_and_hands_over_to_return_mode(ctx):
    # What MAVSDK appends for set_return_to_launch_after_mission(True): RTL in the MISSION frame.
    ctx.mission.replace([_wp(0, 10.0, 0.0, 10.0), _item(1, ms.NAV_RETURN_TO_LAUNCH)])
    ctx.place((0.0, 0.0, -10.0))
    m = Mission(ctx.ctx)
    m.enter(0)
    ctx.fly(m, 20.0)
    assert m.completed and m.then == "AUTO.RTL" and m.completed_text == "Mission finished, returning to launch"
    assert ctx.mission.state == ms.STATE_COMPLETE and ctx.mission.current == 1
    assert ctx.mission.reached == [0, 1]
    m.enter(0)  # started again: from the top, no hand-over pending
    assert m.then is None and ctx.mission.current == 0 and ctx.mission.state == ms.STATE_ACTIVE


def test_do_jump_repeats_a_section_param2_times_then_goes_on(ctx):
    ctx.mission.replace([_wp(0, 10.0, 0.0, 10.0), _wp(1, 10.0, 10.0, 10.0), _item(2, ms.DO_JUMP, 0, 2),
                         _wp(3, 0.0, 0.0, 10.0)])
    ctx.place((0.0, 0.0, -10.0))
    m = Mission(ctx.ctx)
    m.enter(0)
    ctx.fly(m, 90.0)
    assert ctx.mission.reached == [0, 1, 0, 1, 0, 1, 3] and m.phase == "done"
    assert ctx.mission.jump_counts == {2: 2}
    m.enter(0)  # a completed mission restarts with fresh jump counts
    assert ctx.mission.jump_counts == {}


def test_a_long_loop_of_items_that_fly_nothing_never_stalls_a_tick(ctx):
    speed = ms.MissionItem(1, ms.FRAME_MISSION, ms.DO_CHANGE_SPEED, 1.0, 3.0, -1.0, 0.0, 0, 0, 0.0)
    ctx.mission.replace([_wp(0, 0.0, 0.0, 10.0), speed, _item(2, ms.DO_JUMP, 1, 1000), _wp(3, 5.0, 0.0, 10.0)])
    ctx.place((0.0, 0.0, -10.0))
    m = Mission(ctx.ctx)
    m.enter(0)
    m.update(20_000, 0.02)
    assert m.phase == "skip" and len(ctx.mission.reached) <= 2 * 64  # bounded work per tick
    ctx.fly(m, 30.0)
    assert ctx.mission.jump_counts == {2: 1000} and ctx.mission.reached[-1] == 3


def test_loiter_unlimited_holds_for_good_and_is_never_reached(ctx):
    lat, lon = MapProjection(HOME[0], HOME[1]).reproject(15.0, 0.0)
    it = ms.MissionItem(0, ms.FRAME_GLOBAL_RELATIVE_ALT_INT, ms.NAV_LOITER_UNLIM, 0.0, 0.0, 0.0, 90.0,
                        int(round(lat * 1e7)), int(round(lon * 1e7)), 12.0)
    ctx.mission.replace([it, _wp(1, 0.0, 0.0, 10.0)])
    ctx.place((0.0, 0.0, -10.0))
    m = Mission(ctx.ctx)
    m.enter(0)
    ctx.fly(m, 60.0)
    assert m.phase == "loiter" and ctx.mission.reached == [] and ctx.mission.state == ms.STATE_ACTIVE
    assert ctx.bus.estimate.pos_ned_m == pytest.approx((15.0, 0.0, -12.0), abs=0.05)
    assert ctx.bus.estimate.yaw_rad == pytest.approx(math.pi / 2)  # param4 is its heading


def test_a_takeoff_item_climbs_at_least_to_mis_takeoff_alt(ctx):
    ctx.params.set("MIS_TAKEOFF_ALT", 5.0)
    takeoff = ms.MissionItem(0, ms.FRAME_GLOBAL_RELATIVE_ALT_INT, ms.NAV_TAKEOFF, NAN, NAN, NAN, NAN, 0, 0, 1.5)
    ctx.mission.replace([takeoff, _wp(1, 10.0, 0.0, 10.0)])
    ctx.place((0.0, 0.0, 0.0), landed=True)
    m = Mission(ctx.ctx)
    m.enter(0)
    assert m.target == pytest.approx((0.0, 0.0, -5.0))  # 1.5 m asked, MIS_TAKEOFF_ALT flown (PX4)
    ctx.place((0.0, 0.0, 0.0), landed=False)
    ctx.fly(m, 10.0)
    assert ctx.mission.reached[:1] == [0]


def test_an_item_without_autocontinue_is_reached_then_held(ctx):
    ctx.mission.replace([dataclasses.replace(_wp(0, 10.0, 0.0, 10.0), autocontinue=0), _wp(1, 0.0, 0.0, 10.0)])
    ctx.place((0.0, 0.0, -10.0))
    m = Mission(ctx.ctx)
    m.enter(0)
    ctx.fly(m, 30.0)
    assert m.phase == "wait" and ctx.mission.reached == [0] and ctx.mission.current == 0
    ctx.mission.set_current(1)  # moved on by the ground
    ctx.fly(m, 30.0)
    assert ctx.mission.reached == [0, 1]
