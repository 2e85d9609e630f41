"""Whole-mission checks against home (fcu/mission/feasibility.py), at upload and at start."""

import math

import pytest

from fcuemu.fcu.mission import feasibility
from fcuemu.fcu.mission import store as st

NAN = math.nan
HOME_ALT = 488.0


def it(seq, cmd, z, frame=st.FRAME_GLOBAL_RELATIVE_ALT_INT):
    return st.MissionItem(seq, frame, cmd, NAN, NAN, NAN, NAN, 473977000, 85456000, z)


def store(home=HOME_ALT):
    box = {"home": home}
    return st.MissionStore(check=lambda items: feasibility.check(items, box["home"])), box


def test_a_takeoff_at_or_below_home_is_refused_with_px4s_text():
    s, _ = store()
    for z, frame in ((0.0, st.FRAME_GLOBAL_RELATIVE_ALT_INT), (-5.0, st.FRAME_GLOBAL_RELATIVE_ALT_INT),
                     (HOME_ALT - 1.0, st.FRAME_GLOBAL_INT)):
        with pytest.raises(st.MissionError) as e:
            s.replace([it(0, st.NAV_TAKEOFF, z, frame), it(1, st.NAV_WAYPOINT, 10.0)])
        assert e.value.code == st.MISSION_INVALID_PARAM7
        assert str(e.value).startswith("Mission rejected: Takeoff altitude below home altitude!")
    s.replace([it(0, st.NAV_TAKEOFF, HOME_ALT + 3.0, st.FRAME_GLOBAL_INT), it(1, st.NAV_WAYPOINT, 10.0)])


def test_a_waypoint_into_the_ground_is_refused_a_landing_is_not():
    s, _ = store()
    for cmd in (st.NAV_WAYPOINT, st.NAV_LOITER_TIME, st.NAV_LOITER_UNLIM):
        with pytest.raises(st.MissionError) as e:
            s.replace([it(0, st.NAV_WAYPOINT, 10.0), it(1, cmd, -2.0)])
        assert e.value.code == st.MISSION_INVALID_PARAM7 and "item 1" in str(e.value)
    s.replace([it(0, st.NAV_WAYPOINT, 10.0), it(1, st.NAV_LAND, 0.0)])


def test_takeoff_must_be_the_first_item_with_a_position():
    s, _ = store()
    speed = st.MissionItem(0, st.FRAME_MISSION, st.DO_CHANGE_SPEED, 1.0, 5.0, -1.0, 0.0, 0, 0, 0.0)
    s.replace([speed, it(1, st.NAV_TAKEOFF, 10.0)])
    with pytest.raises(st.MissionError) as e:
        s.replace([it(0, st.NAV_WAYPOINT, 10.0), it(1, st.NAV_TAKEOFF, 10.0)])
    assert e.value.code == st.MISSION_ERROR and "takeoff not first waypoint item" in str(e.value)


def test_without_home_amsl_items_wait_for_the_start():
    s, box = store(home=None)
    s.replace([it(0, st.NAV_TAKEOFF, 400.0, st.FRAME_GLOBAL_INT)])  # no home yet: cannot tell
    assert s.start_refusal(landed=True) is None
    box["home"] = HOME_ALT
    assert s.start_refusal(landed=True).startswith("Mission rejected: Takeoff altitude below home altitude!")
    with pytest.raises(st.MissionError):  # relative items are checked without a home
        s.replace([it(0, st.NAV_WAYPOINT, -3.0)])


def test_a_mission_starting_with_a_landing_cannot_start_on_the_ground():
    s, _ = store()
    s.replace([it(0, st.NAV_LAND, 0.0)])
    assert s.start_refusal(landed=True) == "Mission rejected: starts with landing"
    assert s.start_refusal(landed=False) is None
