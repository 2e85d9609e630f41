import math

import pytest

from fcuemu.fcu.control.attitude import quat_to_euler
from fcuemu.fcu.control.position import G, PositionController, PositionGains, bodyz_to_quat, constrain_xy
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.topics import Estimate, TrajectorySetpoint

NAN = math.nan
DT = 0.02


def est(pos=(0.0, 0.0, -10.0), vel=(0.0, 0.0, 0.0), acc=(0.0, 0.0, 0.0), yaw=0.0):
    q = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
    return Estimate(0, q, (0.0, 0.0, 0.0), 0.0, 0.0, yaw, pos, vel, acc, attitude_valid=True, local_valid=True)


def test_gains_from_params_are_px4_defaults():
    g = PositionGains.from_params(ParamRegistry())
    d = PositionGains()
    for f in PositionGains.__dataclass_fields__:
        assert getattr(g, f) == pytest.approx(getattr(d, f), rel=1e-6), f   # float32 storage


def test_hover_gives_hover_thrust_and_level_attitude():
    pc = PositionController(PositionGains(thr_hover=0.37))
    a = pc.update(TrajectorySetpoint(0, (0.0, 0.0, -10.0)), est(), DT)
    assert a.thrust_body == pytest.approx((0.0, 0.0, -0.37))
    assert a.q_d_wxyz == pytest.approx((1.0, 0.0, 0.0, 0.0))
    assert a.yaw_sp_move_rate_rad_s == 0.0


def test_yaw_nan_keeps_current_yaw_and_yaw_setpoint_is_used():
    pc = PositionController()
    a = pc.update(TrajectorySetpoint(0, (0.0, 0.0, -10.0)), est(yaw=1.0), DT)
    assert quat_to_euler(a.q_d_wxyz)[2] == pytest.approx(1.0)
    a = pc.update(TrajectorySetpoint(0, (0.0, 0.0, -10.0), yaw_rad=-2.0, yawspeed_rad_s=0.3), est(yaw=1.0), DT)
    assert quat_to_euler(a.q_d_wxyz)[2] == pytest.approx(-2.0)
    assert a.yaw_sp_move_rate_rad_s == 0.3


def test_position_error_gives_p_velocity_and_tilt_toward_it():
    pc = PositionController()
    a = pc.update(TrajectorySetpoint(0, (1.0, 0.0, -10.0)), est(), DT)
    assert pc.vel_sp == pytest.approx((0.95, 0.0, 0.0))
    assert pc.acc_sp[0] == pytest.approx(0.95 * 1.8)
    roll, pitch, _ = quat_to_euler(a.q_d_wxyz)
    assert pitch < 0 and roll == pytest.approx(0.0, abs=1e-12)     # nose down to go north
    assert math.tan(-pitch) == pytest.approx(0.95 * 1.8 / G)


def test_velocity_only_setpoint_and_feedforward():
    pc = PositionController()
    sp = TrajectorySetpoint(0, (NAN, NAN, NAN), (2.0, 0.0, -1.0))
    a = pc.update(sp, est(vel=(2.0, 0.0, -1.0)), DT)
    assert a is not None and pc.vel_sp == pytest.approx((2.0, 0.0, -1.0))
    assert quat_to_euler(a.q_d_wxyz)[1] == pytest.approx(0.0, abs=1e-12)
    # position + velocity feed-forward add
    pc.update(TrajectorySetpoint(0, (1.0, 0.0, -10.0), (1.0, 0.0, 0.0)), est(), DT)
    assert pc.vel_sp[0] == pytest.approx(1.95)
    # acceleration feed-forward with velocity control
    pc.reset()
    pc.update(TrajectorySetpoint(0, vel_ned_m_s=(0.0, 0.0, 0.0), acc_ned_m_s2=(1.0, 0.0, 0.0)), est(), DT)
    assert pc.acc_sp[0] == pytest.approx(1.0)


def test_invalid_setpoints_return_none():
    pc = PositionController()
    assert pc.update(TrajectorySetpoint(0), est(), DT) is None                         # nothing set
    assert pc.update(TrajectorySetpoint(0, (1.0, NAN, -10.0)), est(), DT) is None      # x without y
    assert pc.update(TrajectorySetpoint(0, (1.0, 1.0, NAN)), est(), DT) is None         # no z
    assert pc.update(TrajectorySetpoint(0, (1.0, 1.0, -5.0)), est(pos=(NAN, NAN, -5.0)), DT) is None
    # acceleration-only is valid
    assert pc.update(TrajectorySetpoint(0, acc_ned_m_s2=(0.0, 0.0, 0.0)), est(), DT) is not None


def test_velocity_limits():
    pc = PositionController()
    pc.update(TrajectorySetpoint(0, (100.0, 100.0, -10.0)), est(), DT)
    assert math.hypot(pc.vel_sp[0], pc.vel_sp[1]) == pytest.approx(12.0)
    pc.update(TrajectorySetpoint(0, (0.0, 0.0, -100.0)), est(), DT)
    assert pc.vel_sp[2] == pytest.approx(-3.0)
    pc.update(TrajectorySetpoint(0, (0.0, 0.0, 100.0)), est(), DT)
    assert pc.vel_sp[2] == pytest.approx(1.5)
    # position part has priority over the feed-forward
    assert constrain_xy(3.0, 0.0, 0.0, 10.0, 5.0) == pytest.approx((3.0, 4.0))


def test_acceleration_tilt_and_thrust_limits():
    g = PositionGains(acc_max_xy=50.0, tilt_max=math.radians(30.0))
    pc = PositionController(g)
    a = pc.update(TrajectorySetpoint(0, (NAN, NAN, -10.0), (20.0, 0.0, NAN)), est(), DT)
    _, pitch, _ = quat_to_euler(a.q_d_wxyz)
    assert -pitch == pytest.approx(math.radians(30.0))
    pc2 = PositionController()
    pc2.update(TrajectorySetpoint(0, (NAN, NAN, -10.0), (20.0, 0.0, NAN)), est(), DT)
    tx, ty, tz = pc2.thr_sp
    assert tx / -tz == pytest.approx(5.0 / G)       # MPC_ACC_HOR_MAX
    a = PositionController().update(TrajectorySetpoint(0, (0.0, 0.0, -10.0), acc_ned_m_s2=(0.0, 0.0, -50.0)), est(), DT)
    assert -a.thrust_body[2] == pytest.approx(0.5 + 4.0 * 0.5 / G)   # MPC_ACC_UP_MAX
    # Downward the controller is not limited (PX4): thrust falls to MPC_THR_MIN, so a
    # touched-down vehicle shows the low thrust its land detector needs.
    a = pc2.update(TrajectorySetpoint(0, acc_ned_m_s2=(0.0, 0.0, 50.0)), est(), DT)
    assert -a.thrust_body[2] == pytest.approx(0.12)                  # MPC_THR_MIN
    a = pc2.update(TrajectorySetpoint(0, acc_ned_m_s2=(0.0, 0.0, 50.0)), est(), DT, flying=False)
    assert -a.thrust_body[2] == pytest.approx(0.0)
    pc3 = PositionController(PositionGains(thr_max=0.6, acc_max_up=15.0))
    a = pc3.update(TrajectorySetpoint(0, acc_ned_m_s2=(3.0, 0.0, -14.0)), est(), DT)
    tx, ty, tz = pc3.thr_sp
    assert math.sqrt(tx * tx + tz * tz) == pytest.approx(0.6)
    assert tx > 0.0                                     # horizontal margin kept


def test_vertical_anti_windup_at_thrust_limit():
    pc = PositionController(PositionGains(thr_max=0.55, acc_max_up=15.0))
    for _ in range(200):
        pc.update(TrajectorySetpoint(0, (0.0, 0.0, -20.0)), est(), DT)    # climb needs more thrust
    assert pc.vel_int[2] == 0.0
    pc2 = PositionController(PositionGains(thr_max=1.0))
    for _ in range(200):
        pc2.update(TrajectorySetpoint(0, (0.0, 0.0, -20.0)), est(), DT)
    assert pc2.vel_int[2] == 0.0                       # acceleration limit (4 m/s^2) holds it too
    pc3 = PositionController()
    for _ in range(50):
        pc3.update(TrajectorySetpoint(0, (0.0, 0.0, -10.2)), est(), DT)
    assert pc3.vel_int[2] < 0.0                        # unsaturated: integrates


def test_horizontal_tracking_anti_windup():
    pc = PositionController()
    sp = TrajectorySetpoint(0, (NAN, NAN, -10.0), (12.0, 0.0, NAN))
    for _ in range(500):
        pc.update(sp, est(), DT)
    i1 = pc.vel_int[0]
    pc.update(sp, est(), DT)
    # PX4's tracking anti-windup: the integral settles where the unsaturated output tracks the
    # produced acceleration (5 m/s^2, MPC_ACC_HOR_MAX), I = a_prod + e / (2 / P) - P e, instead
    # of growing by I_gain * e * t (= 48 here)
    assert pc.vel_int[0] == pytest.approx(i1, abs=1e-3)   # converged, not growing
    assert pc.vel_int[0] == pytest.approx(5.0 + 12.0 * 1.8 / 2 - 1.8 * 12.0, abs=0.2)


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.5, math.pi])
@pytest.mark.parametrize("bz", [(0.0, 0.0, 1.0), (0.3, -0.2, 1.0), (-0.5, 0.5, 0.6)])
def test_bodyz_to_quat(yaw, bz):
    q = bodyz_to_quat(*bz, yaw)
    w, x, y, z = q
    assert w * w + x * x + y * y + z * z == pytest.approx(1.0)
    col = (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y))
    n = math.sqrt(sum(v * v for v in bz))
    assert col == pytest.approx(tuple(v / n for v in bz), abs=1e-9)
    # the body x axis points along the yaw setpoint (projected into the horizontal plane)
    bx = (1 - 2 * (y * y + z * z), 2 * (x * y + w * z))
    assert math.atan2(bx[1], bx[0]) == pytest.approx(math.atan2(math.sin(yaw), math.cos(yaw)), abs=1e-9) \
        or abs(abs(math.atan2(bx[1], bx[0]) - yaw) - 2 * math.pi) < 1e-9
