"""The geofence: the monitor's geometry alone, then breaches and their failsafe flown in MIL."""

import dataclasses

import pytest
from pymavlink.dialects.v20 import common as m

from fcuemu.fcu.commander.geofence import GeofenceMonitor, inside_polygon
from fcuemu.fcu.estimator.geo import LocalFrame, MapProjection
from fcuemu.fcu.mission import fence as fc
from fcuemu.fcu.mission import store as st
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.topics import Estimate, GeofenceStatus, GpsSample, Home
from fcuemu.tools.mil import MilVehicle
from fcuemu.tools.vehicle_spec import DEFAULT_HOME

T_PERIOD = 4000
HOME_LAT, HOME_LON, HOME_ALT = DEFAULT_HOME
PROJ = MapProjection(HOME_LAT, HOME_LON)


def _latlon(n, e):
    return PROJ.reproject(n, e)


def circle(seq, n, e, radius, inclusion=True):
    lat, lon = _latlon(n, e)
    cmd = fc.FENCE_CIRCLE_INCLUSION if inclusion else fc.FENCE_CIRCLE_EXCLUSION
    return st.MissionItem(seq, 5, cmd, radius, 0, 0, 0, int(round(lat * 1e7)), int(round(lon * 1e7)), 0.0)


def polygon(first_seq, corners_ne, inclusion=True):
    cmd = fc.FENCE_POLYGON_INCLUSION if inclusion else fc.FENCE_POLYGON_EXCLUSION
    out = []
    for i, (n, e) in enumerate(corners_ne):
        lat, lon = _latlon(n, e)
        out.append(st.MissionItem(first_seq + i, 5, cmd, len(corners_ne), 0, 0, 0, int(round(lat * 1e7)),
                                  int(round(lon * 1e7)), 0.0))
    return out


def test_even_odd_rule():
    square = [(0, 0), (10, 0), (10, 10), (0, 10)]
    assert inside_polygon(5, 5, square) and not inside_polygon(15, 5, square) and not inside_polygon(5, -1, square)
    concave = [(0, 0), (10, 0), (10, 10), (5, 3), (0, 10)]
    assert inside_polygon(5, 1, concave) and not inside_polygon(5, 8, concave)


# -- the monitor alone ------------------------------------------------------------------------------------
def _monitor(**params):
    p = ParamRegistry()
    for k, v in params.items():
        p.set(k, v)
    f = fc.FenceStore()
    return GeofenceMonitor(f, p, LocalFrame()), f


def _est(n, e, alt_above_home=10.0, vel=(0.0, 0.0, 0.0)):
    return Estimate(pos_ned_m=(n, e, -alt_above_home), vel_ned_m_s=vel, ref_lat_deg=HOME_LAT, ref_lon_deg=HOME_LON,
                    ref_alt_amsl_m=HOME_ALT, global_valid=True, local_valid=True)


HOME = Home(True, HOME_LAT, HOME_LON, HOME_ALT, (0.0, 0.0, 0.0), 0.0, 1)


def test_each_limit_is_checked_as_px4_does():
    mon, f = _monitor(GF_MAX_HOR_DIST=50.0, GF_MAX_VER_DIST=30.0)
    last = GeofenceStatus()
    assert not mon.check(0, _est(30, 30), None, HOME, last).breached  # 42 m out
    st_ = mon.check(0, _est(40, 40), None, HOME, last)
    assert st_.breached and st_.max_dist_triggered and not st_.max_alt_triggered and st_.breach_count == 1
    assert mon.check(0, _est(0, 0, 31.0), None, HOME, last).max_alt_triggered
    f.replace(polygon(0, [(-20, -20), (-20, 20), (20, 20), (20, -20)]) + [circle(4, 0, 0, 5.0, inclusion=False)])
    assert not mon.check(0, _est(10, 10), None, HOME, last).breached
    assert mon.check(0, _est(25, 0), None, HOME, last).custom_fence_triggered  # outside the square
    assert mon.check(0, _est(1, 1), None, HOME, last).custom_fence_triggered  # inside the exclusion circle


def test_breach_counting_and_the_action_off_switch():
    mon, f = _monitor(GF_MAX_HOR_DIST=10.0)
    s1 = mon.check(1000, _est(20, 0), None, HOME, GeofenceStatus())
    s2 = mon.check(2000, _est(21, 0), None, HOME, s1)
    s3 = mon.check(3000, _est(0, 0), None, HOME, s2)
    s4 = mon.check(4000, _est(20, 0), None, HOME, s3)
    assert (s1.breach_count, s2.breach_count, s4.breach_count) == (1, 1, 2)
    assert s2.breach_time_us == 1000 and s4.breach_time_us == 4000 and not s3.breached
    mon.params.set("GF_ACTION", 0)  # nothing is checked at all, as PX4
    assert not mon.check(5000, _est(99, 0), None, HOME, s4).breached


def test_prediction_checks_the_braking_point_and_gps_can_be_the_source():
    mon, _ = _monitor(GF_MAX_HOR_DIST=50.0, GF_PREDICT=1)
    # 40 m out at 10 m/s outward: stops 10^2 / (2 * 3) = 16.7 m further, beyond the 50 m limit.
    assert mon.check(0, _est(40, 0, vel=(10.0, 0.0, 0.0)), None, HOME, GeofenceStatus()).breached
    assert not mon.check(0, _est(40, 0, vel=(-10.0, 0.0, 0.0)), None, HOME, GeofenceStatus()).breached
    mon.params.set("GF_PREDICT", 0)
    mon.params.set("GF_SOURCE", 1)
    lat, lon = _latlon(60, 0)
    gps = GpsSample(0, 3, lat, lon, HOME_ALT + 10, 1.0, 1.0, (0.0, 0.0, 0.0), 12)
    assert mon.check(0, _est(0, 0), gps, HOME, GeofenceStatus()).breached  # the GPS is outside, the estimate not
    assert not mon.check(0, _est(0, 0), None, HOME, GeofenceStatus()).breached  # no GPS fix: no check


# -- flown in MIL ---------------------------------------------------------------------------------------
def _airborne(**params):
    v = MilVehicle("luukkonen", seed=3, params={"MIS_TAKEOFF_ALT": 5.0, **params}, log=False)
    v.run_to(1_000_000)
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_ACCEPTED
    assert v.command(m.MAV_CMD_NAV_TAKEOFF) == m.MAV_RESULT_ACCEPTED
    v.run_to(10_000_000)
    assert v.fw.commander.mode.name == "AUTO.LOITER" and not v.fw.commander.landed
    return v


def _goto(v, n, e):
    lat, lon = _latlon(n, e)
    return v.command(m.MAV_CMD_DO_REPOSITION, -1, 1, 0, float("nan"), int(lat * 1e7), int(lon * 1e7),
                     HOME_ALT + 5.0, int_frame=m.MAV_FRAME_GLOBAL_INT)


def _run_until(v, cond, seconds):
    end = v.time_us + int(seconds * 1e6)
    while not cond() and v.time_us < end:
        v.run_to(v.time_us + 25 * T_PERIOD)
    return cond()


def _texts(v):
    return [e.text for e in v.events]


@pytest.mark.parametrize("action, mode", [(2, "AUTO.LOITER"), (3, "AUTO.RTL"), (5, "AUTO.LAND")])
def test_a_breach_switches_to_the_gf_action_mode(action, mode):
    v = _airborne(GF_ACTION=action)
    v.fw.fence.replace([circle(0, 0, 0, 25.0)])
    assert _goto(v, 60.0, 0.0) == m.MAV_RESULT_ACCEPTED
    assert _run_until(v, lambda: v.fw.bus.geofence_status.breached, 20)
    v.run_to(v.time_us + 100_000)
    c = v.fw.commander
    assert c.mode.name == mode and c.failsafe == "geofence breached"
    assert "Geofence breached: fence" in _texts(v)
    n = v.fw.bus.estimate.pos_ned_m[0]
    assert 20.0 < n < 35.0  # caught near the fence, not flown on to 60 m
    if mode == "AUTO.LOITER":
        v.run_to(v.time_us + 5_000_000)
        assert v.fw.bus.estimate.pos_ned_m[0] < 35.0  # it stays there


def test_warning_only_says_so_and_terminate_cuts_the_motors():
    v = _airborne(GF_ACTION=1, GF_MAX_HOR_DIST=20.0)
    _goto(v, 40.0, 0.0)
    assert _run_until(v, lambda: v.fw.bus.geofence_status.max_dist_triggered, 20)
    v.run_to(v.time_us + 2_000_000)
    assert v.fw.commander.mode.name == "AUTO.LOITER" and v.fw.commander.failsafe is None  # on its way still
    assert "Geofence breached: maximum distance from home" in _texts(v)
    v = _airborne(GF_ACTION=4, GF_MAX_VER_DIST=8.0)
    v.command(m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, float("nan"), 0, 0, HOME_ALT + 15.0)  # in the air: ignored by PX4
    lat, lon = _latlon(0, 0)
    v.command(m.MAV_CMD_DO_REPOSITION, -1, 1, 0, float("nan"), int(lat * 1e7), int(lon * 1e7), HOME_ALT + 15.0,
              int_frame=m.MAV_FRAME_GLOBAL_INT)
    assert _run_until(v, lambda: not v.fw.commander.armed, 20)
    assert v.fw.commander.terminated and v.fw.bus.geofence_status.max_alt_triggered


def test_the_fence_holds_in_position_mode_too():
    v = _airborne(GF_ACTION=2)
    v.fw.fence.replace([circle(0, 0, 0, 20.0)])
    from fcuemu.fcu.topics import ManualControl

    for k in range(300):  # full stick forward in POSCTL until the fence catches it
        v.fw.set_manual(ManualControl(v.fw.time_us, 1.0, 0.0, 0.5, 0.0))
        v.run_to(v.time_us + 20_000)
        if k == 2:
            assert v.command(m.MAV_CMD_DO_SET_MODE, 1, 3, 0) == m.MAV_RESULT_ACCEPTED
        if v.fw.commander.failsafe:
            break
    assert v.fw.commander.mode.name == "AUTO.LOITER" and v.fw.commander.failsafe == "geofence breached"


def test_arming_outside_the_fence_is_refused_and_a_fence_without_home_is_dropped():
    v = MilVehicle("luukkonen", seed=3, log=False)
    v.run_to(1_000_000)
    v.fw.fence.replace([circle(0, 100, 0, 20.0)])  # home is not inside: PX4 drops the shape
    v.run_to(1_500_000)
    assert v.fw.fence.shapes == () and "Geofence invalid, doesn't contain Home position" in _texts(v)
    v.fw.fence.replace([circle(0, 0, 0, 20.0, inclusion=True), circle(1, 100, 0, 20.0)])
    v.run_to(2_000_000)
    assert len(v.fw.fence.shapes) == 1
    v.set_param("GF_MAX_HOR_DIST", 20.0)
    lat, lon = _latlon(30.0, 0.0)  # home moved 30 m away: the vehicle stands outside the 20 m limit
    assert v.command(m.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, lat, lon, HOME_ALT) == m.MAV_RESULT_ACCEPTED
    v.run_to(4_000_000)
    assert v.fw.bus.geofence_status.breached
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) != m.MAV_RESULT_ACCEPTED
    assert "vehicle outside the geofence" in v.fw.commander.check_failures
