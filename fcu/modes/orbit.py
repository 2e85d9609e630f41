"""POSCTL.ORBIT (PX4's orbit, a position sub-mode): circle a centre at a radius and speed, heading as asked.

MAV_CMD_DO_ORBIT (fcu/mavlink/commands.py -> Commander.orbit) selects the mode and hands it an
`OrbitRequest`; a new DO_ORBIT while orbiting changes the running orbit. As PX4's Orbit task:

- param1 radius, its sign the direction (> 0 clockwise seen from above); NaN keeps the current
  radius and direction (on entry: 1 m, clockwise). |radius| outside [1 m, MC_ORBIT_RAD_MAX] is
  refused ("Orbit radius limit exceeded").
- param2 tangential speed (NaN keeps it; on entry 1 m/s), limited to 10 m/s and to the speed
  whose centripetal acceleration stays under 2 m/s^2 (v = sqrt(2 r)): the speed gives way, not
  the radius. A negative speed reverses the direction.
- param3 yaw behaviour (ORBIT_YAW_BEHAVIOUR; NaN keeps it, on entry 0): 0 front to the centre,
  1 hold the heading it had when commanded, 2 uncontrolled, 3 front tangent to the circle,
  4 yaw stick (MANUAL_CONTROL r), 5 unchanged (on entry: MC_ORBIT_YAW_MOD); other values fly as 0.
  Heading changes are slew-limited at MPC_YAWRAUTO_MAX, with the orbit's rate fed forward.
- param5/6 centre latitude/longitude (NaN: keep; on entry the vehicle's position), param7 the
  orbit altitude AMSL (NaN: keep; on entry the current altitude). param4 is unused, as by PX4.

Off the circle (more than 2 m from the radius or NAV_MC_ALT_RAD from the altitude) it first flies
straight to the nearest point of the circle at MPC_XY_CRUISE, facing the centre; on the circle it
commands the tangential velocity with a radial correction and the centripetal acceleration. The
pitch stick shrinks/grows the radius (MPC_XY_CRUISE m/s at full deflection), the roll stick the
speed (MPC_ACC_HOR m/s^2), the throttle climbs or descends (MPC_Z_VEL_MAX_UP/DN), when the pilot's
MANUAL_CONTROL is fresh. Every tick it publishes what it flies (topics.OrbitStatus, sent as
ORBIT_EXECUTION_STATUS). Any other mode command leaves the orbit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..topics import NAN, OrbitStatus, TrajectorySetpoint
from .base import Approach, Mode, wrap_pi
from .posctl import _deadband

RADIUS_MIN_M = 1.0
VELOCITY_MAX_M_S = 10.0
ACCEL_MAX_M_S2 = 2.0  # centripetal acceleration the speed is limited to
ON_CIRCLE_M = 2.0  # horizontal distance from the circle that counts as on it
ALT_ON_M = 0.8  # PX4 NAV_MC_ALT_RAD
MANUAL_FRESH_S = 0.5

YAW_FRONT_TO_CENTER, YAW_HOLD_INITIAL, YAW_UNCONTROLLED, YAW_FRONT_TANGENT, YAW_RC, YAW_UNCHANGED = range(6)


@dataclass(frozen=True, slots=True)
class OrbitRequest:
    """A DO_ORBIT's parameters as sent; NaN = keep (see the module docstring)."""

    radius_m: float = NAN
    velocity_m_s: float = NAN
    yaw_behaviour: float = NAN
    lat_deg: float = NAN
    lon_deg: float = NAN
    alt_amsl_m: float = NAN


def sanitize(radius_m: float, velocity_m_s: float, radius_max_m: float) -> tuple[float, float]:
    """PX4's limits: radius into [1, max], speed into +-10 m/s and under sqrt(a_max r)."""
    r = min(max(radius_m, RADIUS_MIN_M), radius_max_m)
    v = min(max(velocity_m_s, -VELOCITY_MAX_M_S), VELOCITY_MAX_M_S)
    if v * v >= ACCEL_MAX_M_S2 * r:
        v = math.copysign(math.sqrt(ACCEL_MAX_M_S2 * r), v)
    return r, v


def _fin(x: float) -> bool:
    return x == x and x not in (math.inf, -math.inf)


class Orbit(Mode):
    name = "POSCTL.ORBIT"
    needs_local = True
    orbits = True  # flies DO_ORBIT requests (Commander.orbit)

    def enter(self, t_us: int) -> None:
        e = self.ctx.estimate
        self.radius, self.velocity = sanitize(RADIUS_MIN_M, 1.0, self.ctx.params["MC_ORBIT_RAD_MAX"])
        self.clockwise = True
        self.center = (e.pos_ned_m[0], e.pos_ned_m[1])
        self.z = e.pos_ned_m[2]
        self.yaw_behaviour = YAW_FRONT_TO_CENTER
        self.initial_yaw = e.yaw_rad
        self.yaw_sp = e.yaw_rad
        self.orbiting = False  # flew at least one tick (the 'unchanged' yaw behaviour keeps the running one)
        self.approach = None
        self.in_approach = True
        self.last_t_us = t_us

    # -- the request ------------------------------------------------------------------
    def refusal(self, req: OrbitRequest, fresh: bool) -> str | None:
        """Why `req` cannot be flown (None: it can); `fresh`: the orbit would start with it."""
        radius = abs(req.radius_m) if _fin(req.radius_m) else (RADIUS_MIN_M if fresh else self.radius)
        if not RADIUS_MIN_M <= radius <= self.ctx.params["MC_ORBIT_RAD_MAX"]:
            return "Orbit radius limit exceeded"
        has_lat, has_lon = _fin(req.lat_deg), _fin(req.lon_deg)
        if has_lat and has_lon:
            if not (-90.0 <= req.lat_deg <= 90.0 and -180.0 <= req.lon_deg <= 180.0):
                return f"Orbit denied: centre {req.lat_deg:.7f}, {req.lon_deg:.7f} is not a position"
            if not self.ctx.estimate.global_valid:
                return "Orbit denied: a centre position needs a global position estimate"
        if _fin(req.alt_amsl_m) and not self.ctx.estimate.global_valid:
            return "Orbit denied: an altitude needs a global position estimate"
        return None

    def orbit(self, req: OrbitRequest, t_us: int) -> None:
        """Apply a DO_ORBIT (already checked with `refusal`)."""
        ctx = self.ctx
        e = ctx.estimate
        clockwise = self.velocity > 0 if self.velocity != 0 else self.clockwise
        radius, speed = self.radius, abs(self.velocity)
        if _fin(req.radius_m):
            clockwise = req.radius_m > 0
            radius = abs(req.radius_m)
        if _fin(req.velocity_m_s):
            speed = req.velocity_m_s
        self.clockwise = clockwise
        self.radius, self.velocity = sanitize(radius, speed if clockwise else -speed, ctx.params["MC_ORBIT_RAD_MAX"])
        if _fin(req.yaw_behaviour):
            b = int(req.yaw_behaviour)
            if b == YAW_UNCHANGED:
                if not self.orbiting:
                    self.yaw_behaviour = ctx.params["MC_ORBIT_YAW_MOD"]
            else:
                self.yaw_behaviour = b
        self.initial_yaw = e.yaw_rad
        if _fin(req.lat_deg) and _fin(req.lon_deg):
            n, east, _ = ctx.to_local(req.lat_deg, req.lon_deg, ctx.ref_alt_amsl_m() - self.z)
            self.center = (n, east)
        if _fin(req.alt_amsl_m):
            self.z = ctx.ref_alt_amsl_m() - req.alt_amsl_m
        self.approach = None
        self.in_approach = not self._on_circle()

    # -- flight -----------------------------------------------------------------------------
    def _on_circle(self) -> bool:
        p = self.ctx.estimate.pos_ned_m
        d = math.hypot(p[0] - self.center[0], p[1] - self.center[1])
        return abs(d - self.radius) < ON_CIRCLE_M and abs(p[2] - self.z) < ALT_ON_M

    def _radial_unit(self):
        """Unit vector from the centre to the vehicle (at the centre: along the heading), and the distance."""
        e = self.ctx.estimate
        dn, de = e.pos_ned_m[0] - self.center[0], e.pos_ned_m[1] - self.center[1]
        d = math.hypot(dn, de)
        if d < 1e-3:
            return (math.cos(e.yaw_rad), math.sin(e.yaw_rad)), d
        return (dn / d, de / d), d

    def _manual(self, t_us: int):
        mc = self.ctx.manual
        if mc.time_us < 0 or t_us - mc.time_us > MANUAL_FRESH_S * 1e6:
            return None
        return mc

    def _sticks(self, mc, dt: float) -> None:
        """Pitch stick: radius, roll stick: speed (swapped and signed by direction when facing the tangent)."""
        p = self.ctx.params
        pitch, roll = _deadband(mc.x), _deadband(mc.y)
        if pitch == 0.0 and roll == 0.0:
            return
        s = 1.0 if self.clockwise else -1.0
        radius, v = self.radius, self.velocity
        if self.yaw_behaviour == YAW_FRONT_TANGENT:
            radius -= s * roll * dt * p["MPC_XY_CRUISE"]
            v += s * pitch * dt * p["MPC_ACC_HOR"]
        else:
            radius -= pitch * dt * p["MPC_XY_CRUISE"]
            v += roll * dt * p["MPC_ACC_HOR"]
        self.radius, self.velocity = sanitize(radius, v, p["MC_ORBIT_RAD_MAX"])

    def _vertical(self, mc):
        """(z setpoint or NaN, vz) from the throttle when the pilot moves it; else hold the orbit altitude."""
        if mc is None:
            return self.z, 0.0
        p = self.ctx.params
        c = _deadband(2.0 * min(1.0, max(0.0, mc.z)) - 1.0)
        if c == 0.0:
            return self.z, 0.0
        self.z = self.ctx.estimate.pos_ned_m[2]
        return NAN, -c * (p["MPC_Z_VEL_MAX_UP"] if c > 0 else p["MPC_Z_VEL_MAX_DN"])

    def _circle_yaw(self, u, mc, dt: float):
        """(yaw, yawspeed) of the yaw behaviour on the circle; yaw NaN: not controlled."""
        b = self.yaw_behaviour
        rate = self.velocity / self.radius
        if b == YAW_HOLD_INITIAL:
            return self.initial_yaw, NAN
        if b == YAW_UNCONTROLLED:
            return NAN, NAN
        if b == YAW_FRONT_TANGENT:
            s = 1.0 if self.clockwise else -1.0
            return math.atan2(s * u[0], -s * u[1]), rate
        if b == YAW_RC:
            yawrate = _deadband(mc.r) * math.radians(self.ctx.params["MPC_MAN_Y_MAX"]) if mc is not None else 0.0
            return wrap_pi(self.yaw_sp + yawrate * dt), yawrate
        return math.atan2(-u[1], -u[0]), rate  # front to the centre (and any unknown behaviour)

    def _slew(self, yaw: float, dt: float) -> float:
        step = math.radians(self.ctx.params["MPC_YAWRAUTO_MAX"]) * dt
        err = wrap_pi(yaw - self.yaw_sp)
        self.yaw_sp = wrap_pi(self.yaw_sp + max(-step, min(step, err)))
        return self.yaw_sp

    def update(self, t_us: int, dt: float):
        ctx = self.ctx
        e = ctx.estimate
        mc = self._manual(t_us)
        if mc is not None:
            self._sticks(mc, dt)
        on = self._on_circle()
        if on and self.in_approach:
            self.in_approach = False
            self.approach = None
        elif not on and not self.in_approach:
            self.in_approach = True
        u, d = self._radial_unit()
        if self.in_approach:
            if self.approach is None:
                p = ctx.params
                target = (self.center[0] + u[0] * self.radius, self.center[1] + u[1] * self.radius, self.z)
                self.approach = Approach(e.pos_ned_m, target, p["MPC_XY_CRUISE"], p["MPC_Z_V_AUTO_UP"],
                                         p["MPC_Z_V_AUTO_DN"], p["MPC_ACC_HOR"])
            pos, vel, acc = self.approach.update(dt)
            yaw = math.atan2(-u[1], -u[0]) if d >= 1e-3 else self.yaw_sp
            sp = TrajectorySetpoint(t_us, pos, vel, acc, self._slew(yaw, dt), NAN)
        else:
            z, vz = self._vertical(mc)
            v = self.velocity
            radial = self.radius - d
            vel = (-u[1] * v + radial * u[0], u[0] * v + radial * u[1], vz)
            ac = v * v / self.radius
            yaw, yawspeed = self._circle_yaw(u, mc, dt)
            if yaw == yaw:
                yaw = self._slew(yaw, dt)
            else:
                self.yaw_sp = e.yaw_rad
            sp = TrajectorySetpoint(t_us, (NAN, NAN, z), vel, (-u[0] * ac, -u[1] * ac, NAN), yaw, yawspeed)
        self.orbiting = True
        self._publish(t_us, sp)
        return sp

    def _publish(self, t_us: int, sp: TrajectorySetpoint) -> None:
        ctx = self.ctx
        if not ctx.estimate.global_valid:
            return  # PX4 sends nothing without a global reference
        z = sp.pos_ned_m[2] if sp.pos_ned_m[2] == sp.pos_ned_m[2] else ctx.estimate.pos_ned_m[2]
        lat, lon, _ = ctx.to_global((self.center[0], self.center[1], z))
        radius = self.radius if self.velocity >= 0 else -self.radius
        ctx.publish_orbit_status(OrbitStatus(t_us, radius, lat, lon, ctx.ref_alt_amsl_m() - z, self.yaw_behaviour))
