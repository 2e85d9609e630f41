"""PX4's multicopter position controller (PositionControl + ControlMath), pure and float-only.

Cascade, per step (NED, SI; PX4's NaN convention: a NaN setpoint component is not
controlled, each axis needs a position, velocity or acceleration, x and y in pairs)::

    vel_sp  = ff_vel + MPC_{XY,Z}_P * (pos_sp - pos)        (NaN terms drop out)
              xy: norm <= MPC_XY_VEL_MAX, the position part has priority over the ff
              z:  -MPC_Z_VEL_MAX_UP <= vel_sp_z <= MPC_Z_VEL_MAX_DN
    acc_sp  = ff_acc + P*(vel_sp - vel) + I - D*accel      (MPC_*_VEL_{P,I,D}_ACC)
              then |acc_xy| <= MPC_ACC_HOR_MAX, acc_z >= -MPC_ACC_UP_MAX (downward unlimited, as PX4)
              (our addition: PX4 leaves these to the trajectory generator)
    body_z  = normalize(-acc_x, -acc_y, g)                  (decoupled from acc_z, as PX4)
              tilt <= MPC_TILTMAX_AIR
    thrust  = (acc_z * h/g - h) / cos(tilt) along body_z,   h = MPC_THR_HOVER,
              |thrust| >= MPC_THR_MIN; vertical has priority up to MPC_THR_MAX keeping
              MPC_THR_XY_MARG of horizontal thrust
    I       : z stops integrating against a thrust limit (and against the acceleration
              limit); xy uses PX4's tracking anti-windup (gain 2/P) on the produced
              acceleration; |I_z| <= g.
    attitude: body z = -thrust direction, body x from the yaw setpoint (yaw NaN = current yaw),
              collective = |thrust|.

Output: ``AttitudeSetpoint`` (``q_d_wxyz``, ``thrust_body = (0, 0, -collective)``,
``yaw_sp_move_rate_rad_s`` = yawspeed setpoint or 0), or None when the setpoint is not
valid for the estimate (PX4's ``_inputValid``), in which case the caller must fail safe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..topics import AttitudeSetpoint

G = 9.80665
_NAN = math.nan


def _fin(v: float) -> bool:
    return v - v == 0.0  # False for NaN and inf


@dataclass(frozen=True, slots=True)
class PositionGains:
    pos_p: tuple[float, float, float] = (0.95, 0.95, 1.0)
    vel_p: tuple[float, float, float] = (1.8, 1.8, 4.0)
    vel_i: tuple[float, float, float] = (0.4, 0.4, 2.0)
    vel_d: tuple[float, float, float] = (0.2, 0.2, 0.0)
    vel_max_xy: float = 12.0
    vel_max_up: float = 3.0
    vel_max_dn: float = 1.5
    acc_max_xy: float = 5.0
    acc_max_up: float = 4.0
    acc_max_dn: float = 3.0
    tilt_max: float = math.radians(45.0)
    thr_min: float = 0.12
    thr_max: float = 1.0
    thr_hover: float = 0.5
    thr_xy_margin: float = 0.3

    @classmethod
    def from_params(cls, params) -> "PositionGains":
        xy, z = params["MPC_XY_P"], params["MPC_Z_P"]
        return cls((xy, xy, z),
                   (params["MPC_XY_VEL_P_ACC"],) * 2 + (params["MPC_Z_VEL_P_ACC"],),
                   (params["MPC_XY_VEL_I_ACC"],) * 2 + (params["MPC_Z_VEL_I_ACC"],),
                   (params["MPC_XY_VEL_D_ACC"],) * 2 + (params["MPC_Z_VEL_D_ACC"],),
                   params["MPC_XY_VEL_MAX"], params["MPC_Z_VEL_MAX_UP"], params["MPC_Z_VEL_MAX_DN"],
                   params["MPC_ACC_HOR_MAX"], params["MPC_ACC_UP_MAX"], params["MPC_ACC_DOWN_MAX"],
                   math.radians(params["MPC_TILTMAX_AIR"]), params["MPC_THR_MIN"],
                   params["MPC_THR_MAX"], params["MPC_THR_HOVER"], params["MPC_THR_XY_MARG"])


def constrain_xy(v0x, v0y, v1x, v1y, vmax):
    """PX4 ControlMath::constrainXY: v0 + v1 limited to vmax, v0 has priority."""
    sx, sy = v0x + v1x, v0y + v1y
    if sx * sx + sy * sy <= vmax * vmax:
        return sx, sy
    n0 = math.sqrt(v0x * v0x + v0y * v0y)
    if n0 >= vmax:
        return v0x / n0 * vmax, v0y / n0 * vmax
    dx, dy = v1x - v0x, v1y - v0y
    if math.sqrt(dx * dx + dy * dy) < 0.001:
        return v0x / n0 * vmax, v0y / n0 * vmax
    n1 = math.sqrt(v1x * v1x + v1y * v1y)
    if n0 < 0.001:
        return (v1x / n1 * vmax, v1y / n1 * vmax) if n1 > 0.0 else (sx, sy)
    ux, uy = v1x / n1, v1y / n1
    m = ux * v0x + uy * v0y
    c = v0x * v0x + v0y * v0y - vmax * vmax
    s = -m + math.sqrt(m * m - c)
    return v0x + ux * s, v0y + uy * s


def bodyz_to_quat(bx: float, by: float, bz: float, yaw: float):
    """PX4 ControlMath::bodyzToAttitude: desired body z (world NED, any length) + yaw -> q."""
    n2 = bx * bx + by * by + bz * bz
    if n2 < 1e-12:
        bx, by, bz = 0.0, 0.0, 1.0
    else:
        n = 1.0 / math.sqrt(n2)
        bx, by, bz = bx * n, by * n, bz * n
    # y_C = (-sin yaw, cos yaw, 0); body_x = y_C x body_z
    yx, yy = -math.sin(yaw), math.cos(yaw)
    xx, xy, xz = yy * bz, -yx * bz, yx * by - yy * bx
    if bz < 0.0:
        xx, xy, xz = -xx, -xy, -xz
    if -1e-6 < bz < 1e-6:
        xx, xy, xz = 0.0, 0.0, 1.0
    n = 1.0 / math.sqrt(xx * xx + xy * xy + xz * xz)
    xx, xy, xz = xx * n, xy * n, xz * n
    # body_y = body_z x body_x
    yx_, yy_, yz_ = by * xz - bz * xy, bz * xx - bx * xz, bx * xy - by * xx
    # R = [x y z] columns -> quaternion (PX4's Quaternion(Dcm))
    r00, r01, r02 = xx, yx_, bx
    r10, r11, r12 = xy, yy_, by
    r20, r21, r22 = xz, yz_, bz
    t = r00 + r11 + r22
    if t > 0.0:
        t = math.sqrt(1.0 + t)
        w = 0.5 * t
        t = 0.5 / t
        return (w, (r21 - r12) * t, (r02 - r20) * t, (r10 - r01) * t)
    if r00 > r11 and r00 > r22:
        t = math.sqrt(1.0 + r00 - r11 - r22)
        x = 0.5 * t
        t = 0.5 / t
        return ((r21 - r12) * t, x, (r10 + r01) * t, (r02 + r20) * t)
    if r11 > r22:
        t = math.sqrt(1.0 - r00 + r11 - r22)
        y = 0.5 * t
        t = 0.5 / t
        return ((r02 - r20) * t, (r10 + r01) * t, y, (r21 + r12) * t)
    t = math.sqrt(1.0 - r00 - r11 + r22)
    z = 0.5 * t
    t = 0.5 / t
    return ((r10 - r01) * t, (r02 + r20) * t, (r21 + r12) * t, z)


class PositionController:
    """State: the velocity integral ``vel_int``. Last step's internals are kept for logs:
    ``vel_sp``, ``acc_sp``, ``thr_sp`` (NED, normalized thrust vector)."""

    __slots__ = ("gains", "vel_int", "vel_sp", "acc_sp", "thr_sp", "yaw_sp")

    def __init__(self, gains: PositionGains = PositionGains()):
        self.gains = gains
        self.reset()

    def set_gains(self, gains: PositionGains) -> None:
        self.gains = gains

    def reset(self) -> None:
        """Zero the velocity integral (PX4 resets it when position control is (re)engaged)."""
        self.vel_int = [0.0, 0.0, 0.0]
        self.vel_sp = (_NAN, _NAN, _NAN)
        self.acc_sp = (_NAN, _NAN, _NAN)
        self.thr_sp = (0.0, 0.0, 0.0)
        self.yaw_sp = _NAN

    def update(self, sp, est, dt: float, flying: bool = True) -> AttitudeSetpoint | None:
        """``sp``: TrajectorySetpoint; ``est``: Estimate. ``flying=False`` lets the thrust go
        below MPC_THR_MIN (PX4 ramps from zero on takeoff)."""
        g = self.gains
        psx, psy, psz = sp.pos_ned_m
        vfx, vfy, vfz = sp.vel_ned_m_s
        afx, afy, afz = sp.acc_ned_m_s2
        px, py, pz = est.pos_ned_m
        vx, vy, vz = est.vel_ned_m_s
        ax_, ay_, az_ = est.accel_ned_m_s2
        fin = _fin
        # -- input validity (PX4 _inputValid) ----------------------------------------------
        hp, hv, ha = fin(psx), fin(vfx), fin(afx)
        if (hp != fin(psy) or hv != fin(vfy) or ha != fin(afy)
                or not (hp or hv or ha) or not (fin(psz) or fin(vfz) or fin(afz))):
            return None
        if (hp and not (fin(px) and fin(py))) or (fin(psz) and not fin(pz)):
            return None
        if (hv and not (fin(vx) and fin(vy))) or (fin(vfz) and not fin(vz)):
            return None
        # -- position P -> velocity setpoint ---------------------------------------------------
        kp = g.pos_p
        if hp:
            pvx, pvy = (psx - px) * kp[0], (psy - py) * kp[1]
            if hv:
                vsx, vsy = vfx + pvx, vfy + pvy
            else:
                vsx, vsy = pvx, pvy
        else:
            pvx = pvy = 0.0
            vsx, vsy = vfx, vfy
        if fin(psz):
            pvz = (psz - pz) * kp[2]
            vsz = vfz + pvz if fin(vfz) else pvz
        else:
            vsz = vfz
        if fin(vsx):
            vsx, vsy = constrain_xy(pvx, pvy, vsx - pvx, vsy - pvy, g.vel_max_xy)
        if fin(vsz):
            vsz = -g.vel_max_up if vsz < -g.vel_max_up else (g.vel_max_dn if vsz > g.vel_max_dn else vsz)
        self.vel_sp = (vsx, vsy, vsz)
        # -- velocity PID -> acceleration --------------------------------------------------------
        vi = self.vel_int
        if vi[2] > G:
            vi[2] = G
        elif vi[2] < -G:
            vi[2] = -G
        kvp, kvd = g.vel_p, g.vel_d
        if fin(vsx):
            ex, ey = vsx - vx, vsy - vy
            ax = ex * kvp[0] + vi[0] - ax_ * kvd[0]
            ay = ey * kvp[1] + vi[1] - ay_ * kvd[1]
            if fin(afx):
                ax, ay = ax + afx, ay + afy
        else:
            ex = ey = 0.0
            ax, ay = afx, afy
        if fin(vsz):
            ez = vsz - vz
            az = ez * kvp[2] + vi[2] - az_ * kvd[2]
            if fin(afz):
                az += afz
        else:
            ez = 0.0
            az = afz
        if not (fin(ax) and fin(ay) and fin(az)):
            return None
        self.acc_sp = (ax, ay, az)
        # -- acceleration limits (ours) -----------------------------------------------------------
        axl, ayl, azl = ax, ay, az
        n2 = ax * ax + ay * ay
        amax = g.acc_max_xy
        if n2 > amax * amax:
            s = amax / math.sqrt(n2)
            axl, ayl = ax * s, ay * s
        z_limited = 0
        # Upward only: downward the thrust must be free to fall to MPC_THR_MIN, or a
        # touched-down vehicle could never show the low thrust the land detector needs.
        if azl < -g.acc_max_up:
            azl, z_limited = -g.acc_max_up, -1
        # -- acceleration -> thrust (PX4 _accelerationControl, decoupled) ------------------------
        bx, by, bz = -axl, -ayl, G
        n = 1.0 / math.sqrt(bx * bx + by * by + bz * bz)
        bx, by, bz = bx * n, by * n, bz * n
        # limitTilt(body_z, (0,0,1), tilt_max)
        ang = math.acos(bz if bz < 1.0 else 1.0)
        if ang > g.tilt_max:
            rx, ry = bx, by
            rn2 = rx * rx + ry * ry
            if rn2 < 1e-12:
                rx, ry, rn2 = 1.0, 0.0, 1.0
            rn = 1.0 / math.sqrt(rn2)
            st, ct = math.sin(g.tilt_max), math.cos(g.tilt_max)
            bx, by, bz = st * rx * rn, st * ry * rn, ct
        h = g.thr_hover
        thr_min = g.thr_min if flying else 0.0
        thr_ned_z = azl * (h / G) - h
        coll = thr_ned_z / bz
        if coll > -thr_min:
            coll = -thr_min
        tx, ty, tz = bx * coll, by * coll, bz * coll
        # -- vertical anti-windup --------------------------------------------------------------
        thr_max = g.thr_max
        if ((tz >= -thr_min and ez >= 0.0) or (tz <= -thr_max and ez <= 0.0)
                or (z_limited > 0 and ez > 0.0) or (z_limited < 0 and ez < 0.0)):
            ez = 0.0
        # -- thrust saturation: vertical priority with horizontal margin -------------------------
        txy = math.sqrt(tx * tx + ty * ty)
        tmax2 = thr_max * thr_max
        alloc_h = txy if txy < g.thr_xy_margin else g.thr_xy_margin
        tzmax2 = tmax2 - alloc_h * alloc_h
        tzm = -math.sqrt(tzmax2) if tzmax2 > 0.0 else 0.0
        if tz < tzm:
            tz = tzm
        txymax2 = tmax2 - tz * tz
        txymax = math.sqrt(txymax2) if txymax2 > 0.0 else 0.0
        if txy > txymax:
            s = txymax / txy
            tx, ty = tx * s, ty * s
        # -- horizontal tracking anti-windup ---------------------------------------------------
        if fin(vsx):
            kx = G / h
            prx, pry = tx * kx, ty * kx
            if ax * ax + ay * ay > prx * prx + pry * pry:
                arw = 2.0 / kvp[0]
                ex -= arw * (ax - prx)
                ey -= arw * (ay - pry)
            ki = g.vel_i
            vi[0] += ex * ki[0] * dt
            vi[1] += ey * ki[1] * dt
        if fin(vsz):
            vi[2] += ez * g.vel_i[2] * dt
        self.thr_sp = (tx, ty, tz)
        # -- yaw and attitude ---------------------------------------------------------------------
        yaw = sp.yaw_rad
        if not fin(yaw):
            yaw = est.yaw_rad
        self.yaw_sp = yaw
        ysp = sp.yawspeed_rad_s
        if not fin(ysp):
            ysp = 0.0
        q = bodyz_to_quat(-tx, -ty, -tz, yaw)
        return AttitudeSetpoint(est.time_us, q, (0.0, 0.0, -math.sqrt(tx * tx + ty * ty + tz * tz)), ysp)
