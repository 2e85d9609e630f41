"""AUTO.FOLLOW_TARGET and its target estimator: PX4's follow-me semantics on FOLLOW_TARGET reports."""

import math

import pytest

from fcuemu.fcu.modes.base import wrap_pi
from fcuemu.fcu.modes.follow_target import FollowTarget
from fcuemu.fcu.modes.target_estimator import TargetEstimator, gains
from fcuemu.fcu.topics import FollowTargetSample

from .conftest import HOME

NAN = math.nan


class Target:
    """A target moving at `vel` (NED) from `start`, reporting every `every_s` until `until_s`."""

    def __init__(self, ctx, start, vel=(0.0, 0.0, 0.0), every_s=0.5, until_s=math.inf, send_vel=True):
        self.ctx, self.start, self.vel, self.send_vel = ctx, start, vel, send_vel
        self.every, self.until = every_s, until_s
        self.next_s = 0.0

    def pos(self, t_s):
        return tuple(s + v * t_s for s, v in zip(self.start, self.vel))

    def __call__(self, t_s):
        if t_s + 1e-9 < self.next_s or t_s > self.until:
            return
        self.next_s = t_s + self.every
        lat, lon, alt = self.ctx.ctx.to_global(self.pos(t_s))
        bus = self.ctx.bus
        vel = self.vel if self.send_vel else (NAN, NAN, NAN)
        bus.follow_target = FollowTargetSample(int(round(t_s * 1e6)), bus.follow_target.count + 1, lat, lon, alt, vel)


def _rel(ctx, target_pos):
    p = ctx.bus.estimate.pos_ned_m
    return (p[0] - target_pos[0], p[1] - target_pos[1], p[2])


def test_estimator_gains_and_what_a_report_does():
    gp, hp, kp, gv, hv = gains(0.1)
    b = 0.1 ** (1 / 3)
    assert gp == pytest.approx(0.9) and hp == pytest.approx(1.5 * (1 - b) ** 2 * (1 + b))
    assert gains(0.0) == gains(0.1)  # clamped to 0.1..1
    est = TargetEstimator()
    assert not est.valid
    rep = FollowTargetSample(1_000_000, 1, 0.0, 0.0, 0.0, (2.0, 0.0, 0.0))
    est.update(1_000_000, 0.02, rep, (10.0, 0.0, -1.0), 0.1)
    assert est.valid and est.pos == (10.0, 0.0, -1.0) and est.vel == (2.0, 0.0, 0.0)
    est.update(1_500_000, 0.5, rep, None, 0.1)  # no new report: predicted
    assert est.pos[0] == pytest.approx(11.0)
    est.update(4_000_000, 2.5, rep, None, 0.1)  # 3 s without a report: stands still where last seen
    assert est.vel == (0.0, 0.0, 0.0) and est.stale(4_000_000)
    x = est.pos[0]
    est.update(5_000_000, 1.0, rep, None, 0.1)
    assert est.pos[0] == x


def test_follows_behind_at_distance_and_height_facing_the_target(ctx):
    ctx.place((-8.0, 0.0, -8.0))
    m = FollowTarget(ctx.ctx)
    m.enter(0)
    tgt = Target(ctx, (0.0, 0.0, 0.0), vel=(2.0, 0.0, 0.0))
    ctx.fly(m, 30.0, track=tgt)
    rel = _rel(ctx, tgt.pos(ctx.t_us / 1e6))
    assert rel[0] == pytest.approx(-8.0, abs=1.0) and rel[1] == pytest.approx(0.0, abs=0.5)  # behind (FA 180)
    assert rel[2] == pytest.approx(-ctx.params["FLW_TGT_HT"], abs=0.1)  # FLW_TGT_HT above home
    assert ctx.bus.estimate.yaw_rad == pytest.approx(0.0, abs=0.05)  # facing the target
    assert ctx.bus.estimate.vel_ned_m_s[0] == pytest.approx(2.0, abs=0.3)


def test_follow_angle_distance_and_3d_height_come_from_the_parameters(ctx):
    ctx.params.set("FLW_TGT_FA", 90.0)
    ctx.params.set("FLW_TGT_DST", 12.0)
    ctx.params.set("FLW_TGT_HT", 10.0)
    ctx.params.set("FLW_TGT_ALT_M", 2)
    ctx.place((0.0, 12.0, -20.0))
    m = FollowTarget(ctx.ctx)
    m.enter(0)
    tgt = Target(ctx, (0.0, 0.0, -5.0), vel=(2.0, 0.0, 0.0))
    ctx.fly(m, 40.0, track=tgt)
    rel = _rel(ctx, tgt.pos(ctx.t_us / 1e6))
    assert rel[:2] == pytest.approx((0.0, 12.0), abs=1.0)  # to the target's right
    assert rel[2] == pytest.approx(-15.0, abs=0.2)  # 10 m above the target's own altitude


def test_a_change_of_angle_is_flown_around_the_target_at_flw_tgt_max_vel(ctx):
    ctx.place((-8.0, 0.0, -8.0))
    m = FollowTarget(ctx.ctx)
    m.enter(0)
    tgt = Target(ctx, (0.0, 0.0, 0.0))
    ctx.fly(m, 10.0, track=tgt)
    ctx.params.set("FLW_TGT_FA", 0.0)  # from behind (south) to in front (north) of a target facing north
    ctx.fly(m, 1.0, track=tgt)
    sp = m.update(ctx.t_us + 20_000, 0.02)
    speed = math.hypot(sp.vel_ned_m_s[0], sp.vel_ned_m_s[1])
    assert 0.5 < speed <= ctx.params["FLW_TGT_MAX_VEL"] + 1e-6
    ctx.fly(m, 20.0, track=tgt)
    assert _rel(ctx, tgt.pos(0))[:2] == pytest.approx((8.0, 0.0), abs=0.3)


def test_when_the_reports_stop_it_holds_where_the_target_was_last_seen(ctx):
    ctx.place((-8.0, 0.0, -8.0))
    m = FollowTarget(ctx.ctx)
    m.enter(0)
    tgt = Target(ctx, (0.0, 0.0, 0.0), vel=(2.0, 0.0, 0.0), until_s=10.0)
    ctx.fly(m, 12.0, track=tgt)
    assert "Follow target: no target position for 3 s, holding" not in ctx.events
    ctx.fly(m, 2.0, track=tgt)
    assert "Follow target: no target position for 3 s, holding" in ctx.events
    assert m.name == "AUTO.FOLLOW_TARGET"  # still following (nothing) in this mode, as PX4
    ctx.fly(m, 10.0, track=tgt)
    p0 = ctx.bus.estimate.pos_ned_m
    ctx.fly(m, 10.0, track=tgt)
    assert ctx.bus.estimate.pos_ned_m == pytest.approx(p0, abs=0.05)
    assert math.hypot(*ctx.bus.estimate.vel_ned_m_s[:2]) < 0.05


def test_before_any_report_it_holds_and_a_report_older_than_the_timeout_is_no_target(ctx):
    ctx.place((3.0, 4.0, -6.0))
    ctx.bus.follow_target = FollowTargetSample(0, 1, HOME[0], HOME[1], HOME[2], (0.0, 0.0, 0.0))
    ctx.t_us = 10_000_000
    m = FollowTarget(ctx.ctx)
    m.enter(ctx.t_us)
    sp = ctx.fly(m, 5.0)
    assert ctx.bus.estimate.pos_ned_m == pytest.approx((3.0, 4.0, -6.0))
    assert sp.vel_ned_m_s[:2] == (0.0, 0.0) and sp.pos_ned_m[2] == -6.0


def test_far_below_the_follow_height_it_climbs_in_place_first(ctx):
    ctx.place((-20.0, 0.0, -2.0))
    m = FollowTarget(ctx.ctx)
    m.enter(0)
    tgt = Target(ctx, (0.0, 0.0, 0.0))
    tgt(0.0)
    sp = m.update(20_000, 0.02)
    assert sp.vel_ned_m_s[:2] == (0.0, 0.0) and math.isnan(sp.pos_ned_m[0])
    assert sp.pos_ned_m[2] < -2.0  # climbing towards FLW_TGT_HT
    ctx.fly(m, 20.0, track=tgt)
    assert _rel(ctx, tgt.pos(0))[:2] == pytest.approx((-8.0, 0.0), abs=0.3)


def test_a_distant_target_is_approached_at_about_cruise_speed(ctx):
    ctx.place((-200.0, 0.0, -8.0))
    m = FollowTarget(ctx.ctx)
    m.enter(0)
    tgt = Target(ctx, (0.0, 0.0, 0.0))
    tgt(0.0)
    sp = m.update(20_000, 0.02)
    gap = math.hypot(sp.pos_ned_m[0] - (-200.0), sp.pos_ned_m[1])
    assert gap * ctx.params["MPC_XY_P"] == pytest.approx(ctx.params["MPC_XY_CRUISE"])
    assert wrap_pi(ctx.bus.estimate.yaw_rad) == pytest.approx(0.0)
