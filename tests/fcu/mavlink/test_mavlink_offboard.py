"""Offboard setpoint decoding: type_mask -> NaN components, frames, attitude vs body rates."""

import dataclasses
import math

import pytest

from fcuemu.fcu.mavlink.dialect import mavlink as m
from fcuemu.fcu.mavlink.offboard import (SetpointError, attitude_setpoint, global_int_setpoint, local_ned_setpoint)
from fcuemu.fcu.topics import AttitudeSetpoint, Estimate, RatesSetpoint, TrajectorySetpoint

NAN = math.nan


def est(pos=(1.0, 2.0, -5.0), yaw=0.0):
    return Estimate(0, (math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)), (0, 0, 0), 0, 0, yaw, pos, (0, 0, 0))


def local(mask, frame=m.MAV_FRAME_LOCAL_NED, pos=(10.0, 20.0, -3.0), vel=(1.0, 2.0, 3.0), acc=(0.1, 0.2, 0.3),
          yaw=0.5, yaw_rate=0.25):
    return m.MAVLink_set_position_target_local_ned_message(0, 1, 1, frame, mask, *pos, *vel, *acc, yaw, yaw_rate)


def nan_pattern(v):
    return tuple(x != x for x in v)


def test_mavsdk_masks():
    sp = local(2552)  # MAVSDK set_position_ned: position + yaw
    out = local_ned_setpoint(sp, 7, est())
    assert isinstance(out, TrajectorySetpoint) and out.time_us == 7
    assert out.pos_ned_m == (10.0, 20.0, -3.0) and nan_pattern(out.vel_ned_m_s) == (True,) * 3
    assert nan_pattern(out.acc_ned_m_s2) == (True,) * 3
    assert out.yaw_rad == 0.5 and math.isnan(out.yawspeed_rad_s)
    out = local_ned_setpoint(local(2503), 0, est())  # set_velocity_ned: velocity + yaw
    assert nan_pattern(out.pos_ned_m) == (True,) * 3 and out.vel_ned_m_s == (1.0, 2.0, 3.0)
    assert out.yaw_rad == 0.5


def test_every_component_masked_individually():
    for bit, (field, idx) in enumerate([("pos_ned_m", 0), ("pos_ned_m", 1), ("pos_ned_m", 2), ("vel_ned_m_s", 0),
                                        ("vel_ned_m_s", 1), ("vel_ned_m_s", 2), ("acc_ned_m_s2", 0),
                                        ("acc_ned_m_s2", 1), ("acc_ned_m_s2", 2)]):
        out = local_ned_setpoint(local(1 << bit), 0, est())
        assert math.isnan(getattr(out, field)[idx])
        others = [x for f in ("pos_ned_m", "vel_ned_m_s", "acc_ned_m_s2") for x in getattr(out, f)]
        assert sum(x != x for x in others) == 1
    out = local_ned_setpoint(local(1024 | 512), 0, est())  # force bit ignored, yaw ignored
    assert math.isnan(out.yaw_rad) and out.yawspeed_rad_s == 0.25 and out.acc_ned_m_s2 == (0.1, 0.2, 0.3)
    with pytest.raises(SetpointError):
        local_ned_setpoint(local(0x1FF), 0, est())  # nothing to control


def test_offset_and_body_frames():
    e = est(pos=(1.0, 2.0, -5.0), yaw=math.pi / 2)  # facing east
    out = local_ned_setpoint(local(0b111111000, m.MAV_FRAME_LOCAL_OFFSET_NED, pos=(1.0, 0.0, -1.0)), 0, e)
    assert out.pos_ned_m == pytest.approx((2.0, 2.0, -6.0))
    body = local(0b111000111 | 2048, m.MAV_FRAME_BODY_NED, vel=(2.0, 1.0, 0.5))  # forward 2, right 1
    out = local_ned_setpoint(body, 0, e)
    assert out.vel_ned_m_s == pytest.approx((-1.0, 2.0, 0.5))  # forward = east, right = south
    out = local_ned_setpoint(local(0b111111000, m.MAV_FRAME_BODY_OFFSET_NED, pos=(3.0, 0.0, 0.0)), 0, e)
    assert out.pos_ned_m == pytest.approx((1.0, 5.0, -5.0))
    with pytest.raises(SetpointError):
        local_ned_setpoint(local(2552, m.MAV_FRAME_GLOBAL_INT), 0, e)


class _Home:
    valid, alt_amsl_m = True, 500.0


class _Frame:
    def to_local(self, est, lat, lon, alt):
        return ((lat - 47.0) * 111_000.0, (lon - 8.0) * 75_000.0, 500.0 - alt)


def test_global_int_frames():
    e = dataclasses.replace(est(), global_valid=True)
    msg = m.MAVLink_set_position_target_global_int_message(0, 1, 1, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 2552,
                                                           470001000, 80002000, 10.0, 0, 0, 0, 0, 0, 0, 1.0, 0)
    out = global_int_setpoint(msg, 0, e, _Home(), _Frame())
    assert out.pos_ned_m == pytest.approx((11.1, 15.0, -10.0))
    msg.coordinate_frame = m.MAV_FRAME_GLOBAL_INT
    assert global_int_setpoint(msg, 0, e, _Home(), _Frame()).pos_ned_m[2] == pytest.approx(490.0)
    with pytest.raises(SetpointError):
        global_int_setpoint(msg, 0, dataclasses.replace(e, global_valid=False), _Home(), _Frame())


def test_attitude_and_rates():
    q = (math.cos(0.1), math.sin(0.1), 0.0, 0.0)
    msg = m.MAVLink_set_attitude_target_message(0, 1, 1, 7, q, 0, 0, 0, 0.6)  # MAVSDK set_attitude
    out = attitude_setpoint(msg, 3, 0.5)
    assert isinstance(out, AttitudeSetpoint) and out.q_d_wxyz == pytest.approx(q) and out.thrust_body == (0, 0, -0.6)
    msg = m.MAVLink_set_attitude_target_message(0, 1, 1, 128, (1, 0, 0, 0), 0.1, -0.2, 0.3, 0.4)  # set_attitude_rate
    out = attitude_setpoint(msg, 3, 0.5)
    assert isinstance(out, RatesSetpoint) and out.rates_frd_rad_s == pytest.approx((0.1, -0.2, 0.3))
    msg = m.MAVLink_set_attitude_target_message(0, 1, 1, 64 | 3, (2, 0, 0, 0), 0, 0, 0.3, 9.0)
    out = attitude_setpoint(msg, 3, 0.5)
    assert out.q_d_wxyz == (1.0, 0.0, 0.0, 0.0) and out.thrust_body == (0, 0, -0.5)  # normalized; hover thrust
    assert out.yaw_sp_move_rate_rad_s == pytest.approx(0.3)
    with pytest.raises(SetpointError):
        attitude_setpoint(m.MAVLink_set_attitude_target_message(0, 1, 1, 0, (0, 0, 0, 0), 0, 0, 0, 0.5), 0, 0.5)
    with pytest.raises(SetpointError):
        attitude_setpoint(m.MAVLink_set_attitude_target_message(0, 1, 1, 128 | 7, (1, 0, 0, 0), 0, 0, 0, 0.5), 0, 0.5)
