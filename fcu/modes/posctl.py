"""POSCTL, ALTCTL: the pilot's sticks (MANUAL_CONTROL) command velocity / climb rate; centred sticks hold.

PX4 semantics: POSCTL - right stick = horizontal velocity (MPC_VEL_MANUAL at full
deflection, in the heading frame), throttle = climb rate; releasing the sticks
brakes and holds position. ALTCTL - right stick = tilt (as horizontal
acceleration, up to MPC_MAN_TILT_MAX), throttle = climb rate with altitude hold.
Yaw stick = yaw rate (MPC_MAN_Y_MAX). Throttle is 0..1 with 0.5 = hold. POSCTL's stick velocity
goes through collision prevention (CP_DIST > 0; collision_prevention.py).
"""

from __future__ import annotations

import math

from ..topics import NAN, TrajectorySetpoint
from .base import Mode
from .collision_prevention import CollisionPrevention

DEADBAND = 0.05


def _deadband(v: float) -> float:
    if abs(v) < DEADBAND:
        return 0.0
    return (v - math.copysign(DEADBAND, v)) / (1.0 - DEADBAND)


class _Manual(Mode):
    needs_manual = True
    can_arm = True

    def enter(self, t_us: int) -> None:
        e = self.ctx.estimate
        self.yaw = e.yaw_rad
        self.hold_z = e.pos_ned_m[2]
        self.hold_xy = (e.pos_ned_m[0], e.pos_ned_m[1])

    def _vertical(self, throttle: float):
        """(z setpoint or NaN, vz setpoint) from the throttle stick; centred = hold altitude."""
        p = self.ctx.params
        c = _deadband(2.0 * throttle - 1.0)
        if c == 0.0:
            return self.hold_z, 0.0
        vz = -c * (p["MPC_Z_VEL_MAX_UP"] if c > 0 else p["MPC_Z_VEL_MAX_DN"])
        self.hold_z = self.ctx.estimate.pos_ned_m[2]
        return NAN, vz

    def _yaw(self, r: float, dt: float):
        rate = _deadband(r) * math.radians(self.ctx.params["MPC_MAN_Y_MAX"])
        self.yaw = (self.yaw + rate * dt + math.pi) % (2 * math.pi) - math.pi
        return self.yaw, rate


class Posctl(_Manual):
    """With CP_DIST > 0 the stick's velocity goes through PX4's collision prevention
    (collision_prevention.py) against the range sensor's sectors."""
    name = "POSCTL"
    needs_local = True

    def __init__(self, ctx):
        super().__init__(ctx)
        self.cp = CollisionPrevention()

    def update(self, t_us: int, dt: float):
        self.cp.update_map(self.ctx.obstacle_distance, t_us)
        mc = self.ctx.manual
        z, vz = self._vertical(mc.z)
        yaw, yawrate = self._yaw(mc.r, dt)
        fwd, right = _deadband(mc.x), _deadband(mc.y)
        e = self.ctx.estimate
        if fwd == 0.0 and right == 0.0:
            if math.hypot(e.vel_ned_m_s[0], e.vel_ned_m_s[1]) > 0.3 and self.hold_xy is None:
                # Brake first, then lock the position where we stopped.
                return TrajectorySetpoint(t_us, (NAN, NAN, z), (0.0, 0.0, vz), (NAN, NAN, NAN), yaw, yawrate)
            if self.hold_xy is None:
                self.hold_xy = (e.pos_ned_m[0], e.pos_ned_m[1])
            return TrajectorySetpoint(t_us, (self.hold_xy[0], self.hold_xy[1], z), (0.0, 0.0, vz),
                                      (NAN, NAN, NAN), yaw, yawrate)
        self.hold_xy = None
        v = self.ctx.params["MPC_VEL_MANUAL"]
        c, s = math.cos(e.yaw_rad), math.sin(e.yaw_rad)
        vn = v * (fwd * c - right * s)
        ve = v * (fwd * s + right * c)
        vn, ve = self.cp.limit((vn, ve), e.vel_ned_m_s, e.yaw_rad, t_us, self.ctx.params)
        return TrajectorySetpoint(t_us, (NAN, NAN, z), (vn, ve, vz), (NAN, NAN, NAN), yaw, yawrate)


class Altctl(_Manual):
    name = "ALTCTL"
    needs_local = False  # altitude from the baro-aided vertical estimate

    def update(self, t_us: int, dt: float):
        mc = self.ctx.manual
        z, vz = self._vertical(mc.z)
        yaw, yawrate = self._yaw(mc.r, dt)
        g = 9.80665
        tilt = math.radians(self.ctx.params["MPC_MAN_TILT_MAX"])
        fwd, right = _deadband(mc.x), _deadband(mc.y)
        e = self.ctx.estimate
        c, s = math.cos(e.yaw_rad), math.sin(e.yaw_rad)
        a = g * math.tan(tilt)
        an = a * (fwd * c - right * s)
        ae = a * (fwd * s + right * c)
        return TrajectorySetpoint(t_us, (NAN, NAN, z), (NAN, NAN, vz), (an, ae, NAN), yaw, yawrate)
