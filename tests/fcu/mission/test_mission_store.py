"""The stored mission: validation of the items MAVSDK and QGC produce, atomic replacement."""

import math

import pytest

from fcuemu.fcu.mission import store as st

NAN = math.nan


def it(seq, cmd, frame=6, p1=NAN, p2=NAN, p3=NAN, p4=NAN, x=473977000, y=85456000, z=10.0):
    return st.MissionItem(seq, frame, cmd, p1, p2, p3, p4, x, y, z)


def test_mavsdk_items_are_accepted():
    # What MAVSDK's convert_to_int_items produces: takeoff, waypoint (hold, radius, yaw), speed,
    # NAV_DELAY for loiter_time, camera / gimbal items, land, RTL in the MISSION frame.
    items = [it(0, 22), it(1, 16, p1=0.5, p2=1.0, p3=0.0, p4=NAN), it(2, 178, 2, 1.0, 5.0, -1.0, 0.0, 0, 0, NAN),
             it(3, 93, 2, 3.0, -1, -1, -1, 0, 0, 0.0), it(4, 2000, 2, 0, 0, 1, 0, 0, 0, NAN),
             it(5, 1000, 2, -30, 0, NAN, NAN, 0, 0, NAN), it(6, 19, p1=5.0), it(7, 21, z=0.0),
             it(8, 20, 2, z=0.0)]
    s = st.MissionStore()
    s.replace(items)
    assert len(s.items) == 9 and s.state == st.STATE_NOT_STARTED


def test_replace_is_all_or_nothing():
    s = st.MissionStore()
    s.replace([it(0, 16), it(1, 16)])
    v = s.version
    with pytest.raises(st.MissionError) as e:
        s.replace([it(0, 16), it(1, 16, frame=1)])
    assert e.value.code == st.MISSION_UNSUPPORTED_FRAME
    with pytest.raises(st.MissionError) as e:
        s.replace([it(0, 16), it(2, 16)])
    assert e.value.code == st.MISSION_INVALID_SEQUENCE
    with pytest.raises(st.MissionError) as e:
        s.replace([it(i, 16) for i in range(st.MAX_ITEMS + 1)])
    assert e.value.code == st.MISSION_NO_SPACE
    assert len(s.items) == 2 and s.version == v


def test_set_current_bounds():
    s = st.MissionStore()
    s.replace([it(0, 16), it(1, 16)])
    s.state = st.STATE_COMPLETE
    s.set_current(1)
    assert s.current == 1 and s.state == st.STATE_NOT_STARTED
    with pytest.raises(st.MissionError):
        s.set_current(2)


def test_px4_frames_and_commands():
    s = st.MissionStore()
    for frame in (st.FRAME_GLOBAL_TERRAIN_ALT, st.FRAME_GLOBAL_TERRAIN_ALT_INT, 1):  # terrain, local: not PX4's
        with pytest.raises(st.MissionError) as e:
            s.replace([it(0, 16, frame=frame)])
        assert e.value.code == st.MISSION_UNSUPPORTED_FRAME
    s.replace([it(0, 17, p4=90.0), it(1, 177, 2, 0.0, 3.0, x=0, y=0, z=0.0)])  # LOITER_UNLIM, DO_JUMP
    assert len(s.items) == 2


@pytest.mark.parametrize("p1,p2,code", [(5.0, 1.0, st.MISSION_INVALID_PARAM1), (1.0, 1.0, st.MISSION_INVALID_PARAM1),
                                        (-1.0, 1.0, st.MISSION_INVALID_PARAM1), (0.5, 1.0, st.MISSION_INVALID_PARAM1),
                                        (0.0, -1.0, st.MISSION_INVALID_PARAM2),
                                        (0.0, 70000.0, st.MISSION_INVALID_PARAM2),
                                        (0.0, NAN, st.MISSION_INVALID_PARAM2)])
def test_a_do_jump_must_go_to_another_item_a_whole_number_of_times(p1, p2, code):
    s = st.MissionStore()
    with pytest.raises(st.MissionError) as e:
        s.replace([it(0, 16), it(1, 177, 2, p1, p2, x=0, y=0, z=0.0), it(2, 16)])
    assert e.value.code == code


def test_a_climb_or_descent_speed_item_is_refused():
    s = st.MissionStore()
    with pytest.raises(st.MissionError) as e:
        s.replace([it(0, 178, 2, 2.0, 3.0, -1.0, 0.0, 0, 0, NAN)])
    assert e.value.code == st.MISSION_INVALID_PARAM1 and "speed type 2" in str(e.value)
