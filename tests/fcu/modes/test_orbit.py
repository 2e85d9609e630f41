"""POSCTL.ORBIT: PX4's orbit task semantics (radius sign, speed limits, NaN = keep, yaw behaviours, status)."""

import math

import pytest

from fcuemu.fcu.modes.base import wrap_pi
from fcuemu.fcu.modes.orbit import Orbit, OrbitRequest, sanitize

from .conftest import HOME

NAN = math.nan


def _orbit(ctx, pos=(0.0, 0.0, -10.0), yaw=0.0):
    ctx.place(pos, yaw=yaw)
    m = Orbit(ctx.ctx)
    m.enter(0)
    return m


def _latlon(ctx, north, east):
    lat, lon, _ = ctx.ctx.to_global((north, east, 0.0))
    return lat, lon


def _angle(ctx, center):
    p = ctx.bus.estimate.pos_ned_m
    return math.atan2(p[1] - center[1], p[0] - center[0])


def _dist(ctx, center):
    p = ctx.bus.estimate.pos_ned_m
    return math.hypot(p[0] - center[0], p[1] - center[1])


def test_flies_to_the_circle_then_circles_clockwise_at_the_radius_speed_and_altitude(ctx):
    m = _orbit(ctx)
    lat, lon = _latlon(ctx, 30.0, 0.0)
    req = OrbitRequest(10.0, 3.0, 0.0, lat, lon, HOME[2] + 15.0)
    assert m.refusal(req, fresh=True) is None
    m.orbit(req, 0)
    assert m.center == pytest.approx((30.0, 0.0), abs=1e-6) and m.z == pytest.approx(-15.0)
    assert m.in_approach
    sp = m.update(20_000, 0.02)
    assert sp.pos_ned_m[0] == pytest.approx(0.0, abs=0.1)  # a straight line to the nearest point (20, 0, -15)
    assert sp.yaw_rad == pytest.approx(0.0, abs=1e-6)  # facing the centre on the way
    ctx.fly(m, 15.0)
    assert not m.in_approach and _dist(ctx, m.center) == pytest.approx(10.0, abs=0.5)
    assert ctx.bus.estimate.pos_ned_m[2] == pytest.approx(-15.0, abs=0.05)
    a0 = _angle(ctx, m.center)
    ctx.fly(m, 5.0)
    a1 = _angle(ctx, m.center)
    # Clockwise seen from above = the angle from north towards east grows: 3 m/s on 10 m is 0.3 rad/s.
    assert wrap_pi(a1 - a0) == pytest.approx(1.5, abs=0.1)
    assert _dist(ctx, m.center) == pytest.approx(10.0, abs=0.3)
    sp = m.update(ctx.t_us + 20_000, 0.02)
    assert math.hypot(*sp.vel_ned_m_s[:2]) == pytest.approx(3.0, abs=0.3)
    assert math.hypot(*sp.acc_ned_m_s2[:2]) == pytest.approx(0.9, abs=0.01)  # v^2 / r towards the centre
    st = ctx.bus.orbit_status
    assert st.radius_m == 10.0 and (st.lat_deg, st.lon_deg) == pytest.approx((lat, lon), abs=1e-7)
    assert st.alt_amsl_m == pytest.approx(HOME[2] + 15.0, abs=0.05)


def test_a_negative_radius_circles_counter_clockwise_and_reports_a_negative_radius(ctx):
    m = _orbit(ctx)
    lat, lon = _latlon(ctx, -8.0, 0.0)
    m.orbit(OrbitRequest(-8.0, 2.0, NAN, lat, lon, NAN), 0)
    ctx.fly(m, 5.0)
    a0 = _angle(ctx, m.center)
    ctx.fly(m, 4.0)
    assert wrap_pi(_angle(ctx, m.center) - a0) == pytest.approx(-1.0, abs=0.1)
    assert ctx.bus.orbit_status.radius_m == -8.0


def test_limits_as_px4_radius_refused_speed_reduced():
    assert sanitize(20.0, 10.0, 1000.0) == pytest.approx((20.0, math.sqrt(40.0)))  # v^2 < 2 m/s^2 * r
    assert sanitize(500.0, 15.0, 1000.0) == (500.0, 10.0)
    assert sanitize(500.0, -15.0, 1000.0) == (500.0, -10.0)
    assert sanitize(0.2, 0.5, 1000.0) == (1.0, 0.5)


def test_radius_outside_1_m_and_mc_orbit_rad_max_is_refused(ctx):
    m = _orbit(ctx)
    ctx.params.set("MC_ORBIT_RAD_MAX", 50.0)
    assert m.refusal(OrbitRequest(60.0), fresh=True) == "Orbit radius limit exceeded"
    assert m.refusal(OrbitRequest(-0.5), fresh=True) == "Orbit radius limit exceeded"
    assert m.refusal(OrbitRequest(0.0), fresh=True) == "Orbit radius limit exceeded"
    assert m.refusal(OrbitRequest(50.0), fresh=True) is None
    assert "not a position" in m.refusal(OrbitRequest(10.0, NAN, NAN, -214.7483648, -214.7483648), fresh=True)


def test_nan_keeps_on_entry_px4s_defaults_then_the_running_orbit(ctx):
    m = _orbit(ctx, pos=(5.0, 7.0, -12.0))
    m.orbit(OrbitRequest(), 0)  # all NaN: 1 m, 1 m/s around where it was, at its altitude
    assert (m.radius, m.velocity, m.center, m.z, m.yaw_behaviour) == (1.0, 1.0, (5.0, 7.0), -12.0, 0)
    m.orbit(OrbitRequest(15.0, 4.0, 3.0), 0)
    assert (m.radius, m.velocity, m.center, m.yaw_behaviour) == (15.0, 4.0, (5.0, 7.0), 3)
    m.orbit(OrbitRequest(NAN, 2.0, NAN, NAN, NAN, HOME[2] + 20.0), 0)
    assert (m.radius, m.velocity, m.yaw_behaviour, m.z) == (15.0, 2.0, 3, pytest.approx(-20.0))
    m.orbit(OrbitRequest(-15.0), 0)  # the sign alone turns it round, keeping the speed
    assert (m.radius, m.velocity) == (15.0, -2.0)
    m.orbit(OrbitRequest(NAN, -3.0), 0)  # a negative speed reverses it too, as PX4
    assert m.velocity == 3.0


@pytest.mark.parametrize("behaviour", [0, 1, 2, 3])
def test_yaw_behaviours(ctx, behaviour):
    m = _orbit(ctx, yaw=1.0)
    lat, lon = _latlon(ctx, 10.0, 0.0)
    m.orbit(OrbitRequest(10.0, 2.0, float(behaviour), lat, lon, HOME[2] + 10.0), 0)
    ctx.fly(m, 20.0)
    assert not m.in_approach
    sp = m.update(ctx.t_us + 20_000, 0.02)
    p = ctx.bus.estimate.pos_ned_m
    to_center = math.atan2(m.center[1] - p[1], m.center[0] - p[0])
    along = math.atan2(sp.vel_ned_m_s[1], sp.vel_ned_m_s[0])
    if behaviour == 0:
        assert wrap_pi(sp.yaw_rad - to_center) == pytest.approx(0.0, abs=0.05)
        assert sp.yawspeed_rad_s == pytest.approx(0.2)
    elif behaviour == 1:
        assert sp.yaw_rad == pytest.approx(1.0) and math.isnan(sp.yawspeed_rad_s)
    elif behaviour == 2:
        assert math.isnan(sp.yaw_rad) and math.isnan(sp.yawspeed_rad_s)
    else:
        assert wrap_pi(sp.yaw_rad - along) == pytest.approx(0.0, abs=0.15)
        assert sp.yawspeed_rad_s == pytest.approx(0.2)


def test_heading_changes_are_slew_limited_at_mpc_yawrauto_max(ctx):
    m = _orbit(ctx, yaw=0.0)
    lat, lon = _latlon(ctx, 0.0, -10.0)  # centre to the west: the heading must turn to -90 deg
    m.orbit(OrbitRequest(10.0, 2.0, 0.0, lat, lon, NAN), 0)
    sp = m.update(20_000, 0.02)
    assert sp.yaw_rad == pytest.approx(-math.radians(45.0) * 0.02)


def test_unchanged_yaw_takes_mc_orbit_yaw_mod_on_entry_and_keeps_the_running_one(ctx):
    ctx.params.set("MC_ORBIT_YAW_MOD", 3)
    m = _orbit(ctx)
    m.orbit(OrbitRequest(10.0, 2.0, 5.0), 0)
    assert m.yaw_behaviour == 3
    m.orbit(OrbitRequest(NAN, NAN, 1.0), 0)
    m.update(20_000, 0.02)
    m.orbit(OrbitRequest(NAN, NAN, 5.0), 0)
    assert m.yaw_behaviour == 1


def test_the_pitch_stick_changes_the_radius_and_the_roll_stick_the_speed(ctx):
    from fcuemu.fcu.topics import ManualControl

    m = _orbit(ctx)
    m.orbit(OrbitRequest(20.0, 2.0, 0.0), 0)
    ctx.bus.manual_control = ManualControl(0, 1.0, 0.0, 0.5, 0.0)
    m.update(20_000, 1.0)  # one second of full forward pitch: MPC_XY_CRUISE (5 m) smaller
    assert m.radius == pytest.approx(20.0 - ctx.params["MPC_XY_CRUISE"])
    ctx.bus.manual_control = ManualControl(1_020_000, 0.0, 1.0, 0.5, 0.0)
    m.update(1_040_000, 0.5)  # half a second of full right roll: MPC_ACC_HOR * 0.5 faster
    assert m.velocity == pytest.approx(2.0 + 0.5 * ctx.params["MPC_ACC_HOR"])
    m.update(5_000_000, 1.0)  # sticks stale: nothing changes
    assert m.velocity == pytest.approx(2.0 + 0.5 * ctx.params["MPC_ACC_HOR"])


def test_a_centre_needs_a_global_position(ctx):
    m = _orbit(ctx)
    lat, lon = _latlon(ctx, 10.0, 0.0)
    ctx.place((0.0, 0.0, -10.0), local=True)
    import dataclasses

    ctx.bus.estimate = dataclasses.replace(ctx.bus.estimate, global_valid=False)
    assert "global position" in m.refusal(OrbitRequest(10.0, NAN, NAN, lat, lon), fresh=True)
    assert m.refusal(OrbitRequest(10.0), fresh=True) is None
