"""OFFBOARD: the companion computer's latest setpoint, position- or attitude-controlled by its kind."""

import math

from fcuemu.fcu.modes.offboard import Offboard
from fcuemu.fcu.topics import AttitudeSetpoint, OffboardSetpoint, TrajectorySetpoint

NAN = math.nan


def test_follows_the_latest_setpoint_and_is_position_controlled_only_for_trajectories(ctx):
    ctx.place((1.0, 1.0, -5.0))
    m = Offboard(ctx.ctx)
    traj = TrajectorySetpoint(0, (NAN, NAN, NAN), (1.0, 0.0, 0.0))
    ctx.bus.offboard_setpoint = OffboardSetpoint(0, 1, traj)
    m.enter(0)
    assert m.update(20_000, 0.02) is traj and m.position_controlled
    att = AttitudeSetpoint(0, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, -0.5))
    ctx.bus.offboard_setpoint = OffboardSetpoint(30_000, 2, att)
    assert m.update(40_000, 0.02) is att and not m.position_controlled
    assert m.needs_offboard and m.can_arm


def test_without_a_setpoint_it_holds_where_it_entered(ctx):
    ctx.place((1.0, 2.0, -5.0), yaw=0.4)
    m = Offboard(ctx.ctx)
    m.enter(0)
    sp = m.update(20_000, 0.02)
    assert sp.pos_ned_m == (1.0, 2.0, -5.0) and sp.yaw_rad == 0.4


def test_freshness_is_vehicle_time():
    sp = OffboardSetpoint(1_000_000, 1, None)
    assert sp.fresh(1_400_000, 0.5) and not sp.fresh(1_600_000, 0.5) and not OffboardSetpoint().fresh(0, 1.0)


def test_needs_a_local_position_only_for_trajectory_setpoints(ctx):
    """PX4's offboard check: an attitude or rates stream flies without a position estimate."""
    m = Offboard(ctx.ctx)
    assert m.needs_local  # no stream yet
    ctx.bus.offboard_setpoint = OffboardSetpoint(0, 1, TrajectorySetpoint(0, (1.0, 0.0, -5.0)))
    assert m.needs_local
    ctx.bus.offboard_setpoint = OffboardSetpoint(0, 2, AttitudeSetpoint(0, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, -0.5)))
    assert not m.needs_local
