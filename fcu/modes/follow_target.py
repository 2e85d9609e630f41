"""AUTO.FOLLOW_TARGET (PX4's follow-me): keep a distance, angle and height from a target reporting FOLLOW_TARGET.

The target's reports (MAVSDK follow_me sends its set_target_location once a second and at every
call; a ground station its own GPS) arrive on the bus (topics.FollowTargetSample); the mode's
TargetEstimator (target_estimator.py) turns them into a target position and velocity. As PX4's
AutoFollowTarget task:

- The follow point is FLW_TGT_DST from the target at FLW_TGT_FA degrees from the target's course
  (0 in front, 90 to its right, 180 behind), the course following the target's velocity once it
  moves faster than 1 m/s. A change of angle is flown around the target at most FLW_TGT_MAX_VEL
  tangentially (and 2 m/s^2).
- Height: FLW_TGT_HT above home (FLW_TGT_ALT_M 0), above the ground below (1), or above the
  target's reported altitude (2). While more than 3 m from that height it climbs or descends in
  place before following horizontally.
- The vehicle faces the target once it is more than 1 m away; it flies the follow point with the
  target's velocity fed forward, approaching a distant one at about MPC_XY_CRUISE.
- Below 1 m above the ground (in flight) it only climbs, at 0.2 m/s.
- Before the first report it holds its position and altitude. When the reports stop for 3 s the
  estimate stops moving where the target was last seen: the vehicle holds its follow point (still
  in this mode, as PX4), and says so; a new report resumes the following.

FLW_TGT_RS tunes the estimator. Leaving: any mode command (MAVSDK's follow_me.stop() selects Hold).
"""

from __future__ import annotations

import math

from ..topics import NAN, TrajectorySetpoint
from .base import Mode, wrap_pi
from .target_estimator import TargetEstimator

COURSE_SPEED_MIN_M_S = 1.0  # the target's course follows its velocity above this speed
ORBIT_ACCEL_M_S2 = 2.0  # tangential acceleration of a follow-angle change
ALT_FIRST_M = 3.0  # further than this from the follow height: vertical only
YAW_MIN_DISTANCE_M = 1.0
SAFETY_ALT_M = 1.0
EMERGENCY_CLIMB_M_S = 0.2
ALT_HOME, ALT_TERRAIN, ALT_TARGET = 0, 1, 2


class FollowTarget(Mode):
    name = "AUTO.FOLLOW_TARGET"
    needs_local = True
    needs_global = True  # the reports are global positions
    needs_home = True  # the default height is above home
    auto = True

    def enter(self, t_us: int) -> None:
        e = self.ctx.estimate
        self.est = TargetEstimator()
        # A report that is already stale when the mode starts is no target.
        ft = self.ctx.follow_target
        if ft.time_us < 0 or t_us - ft.time_us >= 3_000_000:
            self.est.seen = ft.count
        self.hold = (e.pos_ned_m[0], e.pos_ned_m[1], e.pos_ned_m[2])
        self.yaw = e.yaw_rad
        self.course = 0.0  # the target's course (PX4 starts from north), followed once it moves
        self.angle = None  # the orbit angle setpoint around the target (target -> vehicle)
        self.angle_rate = 0.0
        self.lost = False

    def _follow_height_z(self, target_z: float) -> float:
        p = self.ctx.params
        height = p["FLW_TGT_HT"]
        mode = p["FLW_TGT_ALT_M"]
        e = self.ctx.estimate
        if mode == ALT_TARGET:
            return target_z - height
        if mode == ALT_TERRAIN:
            return e.pos_ned_m[2] + e.dist_bottom_m - height
        return self.ctx.home.pos_ned_m[2] - height

    def _orbit_angle(self, wanted: float, dist: float, dt: float) -> float:
        """Move the orbit angle towards `wanted`, tangential speed <= FLW_TGT_MAX_VEL, accel <= 2 m/s^2."""
        if self.angle is None:
            self.angle = wanted
            return wanted
        err = wrap_pi(wanted - self.angle)
        w_max = self.ctx.params["FLW_TGT_MAX_VEL"] / dist
        a_max = ORBIT_ACCEL_M_S2 / dist
        w_stop = math.sqrt(2.0 * a_max * abs(err))
        w_goal = math.copysign(min(w_max, w_stop), err)
        step = a_max * dt
        self.angle_rate += max(-step, min(step, w_goal - self.angle_rate))
        if abs(err) < 1e-4 and abs(self.angle_rate) < a_max * dt:
            self.angle, self.angle_rate = wanted, 0.0
        else:
            self.angle = wrap_pi(self.angle + self.angle_rate * dt)
        return self.angle

    def update(self, t_us: int, dt: float):
        ctx = self.ctx
        e = ctx.estimate
        ft = ctx.follow_target
        new = ft.time_us >= 0 and ft.count != self.est.seen
        pos_ned = ctx.to_local(ft.lat_deg, ft.lon_deg, ft.alt_amsl_m) if new else None
        self.est.update(t_us, dt, ft, pos_ned, ctx.params["FLW_TGT_RS"])
        est = self.est
        if not est.valid:
            return TrajectorySetpoint(t_us, (NAN, NAN, self.hold[2]), (0.0, 0.0, 0.0), (NAN, NAN, NAN), self.yaw, NAN)
        stale = est.stale(t_us)
        if stale != self.lost:
            self.lost = stale
            ctx.event(4 if stale else 6, "Follow target: no target position for 3 s, holding" if stale
                      else "Follow target: following")
        tp, tv = est.pos, est.vel
        if math.hypot(tv[0], tv[1]) >= COURSE_SPEED_MIN_M_S:
            self.course = math.atan2(tv[1], tv[0])
        dist = ctx.params["FLW_TGT_DST"]
        angle = self._orbit_angle(wrap_pi(self.course + math.radians(ctx.params["FLW_TGT_FA"])), dist, dt)
        z = self._follow_height_z(tp[2])
        c, s = math.cos(angle), math.sin(angle)
        want = (tp[0] + c * dist, tp[1] + s * dist, z)
        to_target = (tp[0] - e.pos_ned_m[0], tp[1] - e.pos_ned_m[1])
        if math.hypot(*to_target) > YAW_MIN_DISTANCE_M:
            self.yaw = math.atan2(to_target[1], to_target[0])
        if abs(z - e.pos_ned_m[2]) >= ALT_FIRST_M:
            sp = TrajectorySetpoint(t_us, (NAN, NAN, self._leash_z(z)), (0.0, 0.0, 0.0), (NAN, NAN, NAN), self.yaw, NAN)
        else:
            w = self.angle_rate
            vel = (tv[0] - s * w * dist, tv[1] + c * w * dist, 0.0)
            acc = (-c * w * w * dist, -s * w * w * dist, NAN)
            sp = TrajectorySetpoint(t_us, self._leash_xy(want), vel, acc, self.yaw, NAN)
        if not ctx.landed and e.dist_bottom_m < SAFETY_ALT_M:
            sp = TrajectorySetpoint(t_us, (NAN, NAN, NAN), (0.0, 0.0, -EMERGENCY_CLIMB_M_S), (NAN, NAN, NAN),
                                    self.yaw, NAN)
        return sp

    def _leash_xy(self, want):
        """The follow point, brought within MPC_XY_CRUISE / MPC_XY_P of the vehicle: a distant one is
        approached at about the cruise speed instead of at the controller's limit."""
        p = self.ctx.params
        e = self.ctx.estimate.pos_ned_m
        leash = p["MPC_XY_CRUISE"] / max(p["MPC_XY_P"], 0.1)
        dn, de = want[0] - e[0], want[1] - e[1]
        d = math.hypot(dn, de)
        if d > leash:
            return (e[0] + dn * leash / d, e[1] + de * leash / d, want[2])
        return want

    def _leash_z(self, z: float) -> float:
        p = self.ctx.params
        ez = self.ctx.estimate.pos_ned_m[2]
        up = p["MPC_Z_V_AUTO_UP"] / max(p["MPC_Z_P"], 0.1)
        down = p["MPC_Z_V_AUTO_DN"] / max(p["MPC_Z_P"], 0.1)
        return min(max(z, ez - up), ez + down)
