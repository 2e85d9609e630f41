"""POSCTL, ALTCTL, STABILIZED / MANUAL: the pilot's sticks (MANUAL_CONTROL) as PX4 reads them."""

import math

import pytest

from fcuemu.fcu.control.attitude import quat_to_euler
from fcuemu.fcu.modes.posctl import Altctl, Posctl
from fcuemu.fcu.modes.stabilized import Manual, Stabilized
from fcuemu.fcu.topics import AttitudeSetpoint, ManualControl


def _sticks(ctx, x=0.0, y=0.0, z=0.5, r=0.0):
    ctx.bus.manual_control = ManualControl(0, x, y, z, r)


def test_posctl_centred_sticks_hold_position_and_height(ctx):
    ctx.place((3.0, 4.0, -10.0))
    m = Posctl(ctx.ctx)
    m.enter(0)
    _sticks(ctx)
    sp = m.update(20_000, 0.02)
    assert sp.pos_ned_m == (3.0, 4.0, -10.0) and sp.vel_ned_m_s == (0.0, 0.0, 0.0)
    assert m.needs_manual and m.can_arm and m.position_controlled


def test_posctl_forward_stick_is_velocity_in_the_heading_frame_and_throttle_climbs(ctx):
    ctx.place((0.0, 0.0, -10.0), yaw=math.pi / 2)  # facing east
    m = Posctl(ctx.ctx)
    m.enter(0)
    _sticks(ctx, x=1.0, z=1.0)
    sp = m.update(20_000, 0.02)
    v = ctx.params["MPC_VEL_MANUAL"]
    assert sp.vel_ned_m_s[0] == pytest.approx(0.0, abs=1e-9) and sp.vel_ned_m_s[1] == pytest.approx(v)
    assert sp.vel_ned_m_s[2] == pytest.approx(-ctx.params["MPC_Z_VEL_MAX_UP"])
    assert math.isnan(sp.pos_ned_m[0]) and math.isnan(sp.pos_ned_m[2])


def test_posctl_released_sticks_brake_before_locking_the_position(ctx):
    ctx.place((0.0, 0.0, -10.0), vel=(3.0, 0.0, 0.0))
    m = Posctl(ctx.ctx)
    m.enter(0)
    _sticks(ctx, x=1.0)
    m.update(20_000, 0.02)
    _sticks(ctx)
    sp = m.update(40_000, 0.02)
    assert math.isnan(sp.pos_ned_m[0]) and sp.vel_ned_m_s[:2] == (0.0, 0.0)  # braking
    ctx.place((7.0, 0.0, -10.0))
    sp = m.update(60_000, 0.02)
    assert sp.pos_ned_m[:2] == (7.0, 0.0)  # stopped: hold here


def test_yaw_stick_turns_at_mpc_man_y_max(ctx):
    m = Posctl(ctx.ctx)
    m.enter(0)
    _sticks(ctx, r=1.0)
    sp = m.update(20_000, 0.02)
    assert sp.yawspeed_rad_s == pytest.approx(math.radians(ctx.params["MPC_MAN_Y_MAX"]))


def test_altctl_stick_is_tilt_as_acceleration_and_holds_height(ctx):
    ctx.place((0.0, 0.0, -10.0))
    m = Altctl(ctx.ctx)
    m.enter(0)
    _sticks(ctx, x=1.0)
    sp = m.update(20_000, 0.02)
    a = 9.80665 * math.tan(math.radians(ctx.params["MPC_MAN_TILT_MAX"]))
    assert sp.acc_ned_m_s2[0] == pytest.approx(a) and sp.pos_ned_m[2] == -10.0
    assert not m.needs_local


@pytest.mark.parametrize("cls", [Stabilized, Manual])
def test_stabilized_sticks_are_attitude_and_throttle_maps_around_hover(ctx, cls):
    m = cls(ctx.ctx)
    m.enter(0)
    p = ctx.params
    _sticks(ctx, y=1.0, z=0.5)
    sp = m.update(20_000, 0.02)
    assert isinstance(sp, AttitudeSetpoint) and not m.position_controlled
    roll, pitch, _ = quat_to_euler(sp.q_d_wxyz)
    assert roll == pytest.approx(math.radians(p["MPC_MAN_TILT_MAX"])) and pitch == pytest.approx(0.0, abs=1e-9)
    assert -sp.thrust_body[2] == pytest.approx(p["MPC_THR_HOVER"])
    _sticks(ctx, z=0.0)
    assert -m.update(40_000, 0.02).thrust_body[2] == pytest.approx(p["MPC_THR_MIN"])
    _sticks(ctx, z=1.0)
    assert -m.update(60_000, 0.02).thrust_body[2] == pytest.approx(p["MPC_THR_MAX"])
