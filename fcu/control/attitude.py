r"""Attitude laws: PX4's quaternion P controller, and the seeds' Euler PID and backstepping.

Which one runs is ATT_CTRL_MODE (0 = PX4 cascade, 1 = Euler PID, 2 = backstepping; see
``fcu/control/chain.py``). Quaternions are scalar-first (w, x, y, z), body FRD, world NED.

**Mode 0, PX4 (AttitudeControl).** The desired attitude is first reduced to the one that
only corrects the thrust direction (shortest rotation of body z onto desired body z);
the yaw part of the remaining rotation is scaled by MC_YAW_WEIGHT; the error quaternion
``qe = q^-1 * qd`` gives ``e = 2 sign(qe_w) qe_xyz`` and ``rate_sp = P .* e`` (yaw P is
divided by the yaw weight to compensate), plus the yaw-rate feed-forward about the world
z axis (``R^T e_z * yawspeed``), clamped to MC_*RATE_MAX. Output: body-rate setpoint.

**Mode 1, Euler-angle PID (seed 002 eqs. 18-20, seed 000 Table II).** Per Euler angle
(ZYX roll, pitch, yaw from the estimate) ``U = I_axis * (P e + I int(e) + D (rate_d - rate))``
with ``e = angle_d - angle`` (yaw wrapped to +-pi) and ``rate`` the Euler-angle rates
computed from the gyro (``W^-1 omega``), so the D term is on the measurement without
differentiating. The gains are in angular acceleration per error (1/s^2, 1/s^3, 1/s) and
multiplied by VEH_IXX/IYY/IZZ: one set fits every airframe. Output: body torque, N m.

**Mode 2, backstepping (seed 000, Bouabdallah's form).** Model per axis (body rates for
the Euler rates, exact at hover, as in the seed; FRD, ``Omega_r = sum_CCW w - sum_CW w``,
CCW seen from above, which for rotor spin vectors ``-w e_z`` (CCW) / ``+w e_z`` (CW) makes
the gyroscopic torque ``-omega x h_r`` equal to ``(+Jr q Omega_r, -Jr p Omega_r, 0)``)::

    x1 = phi,   x2 = p:   x2' = a1 q r + a2 q Omega_r + b1 U2,   a1 = (Iy-Iz)/Ix, a2 = Jr/Ix
    x3 = theta, x4 = q:   x4' = a3 p r + a4 p Omega_r + b2 U3,   a3 = (Iz-Ix)/Iy, a4 = -Jr/Iy
    x5 = psi,   x6 = r:   x6' = a5 p q + b3 U4,                  a5 = (Ix-Iy)/Iz

We take U in N m, so ``b1 = 1/Ix, b2 = 1/Iy, b3 = 1/Iz`` (the seed's ``b1 = l/Ix`` makes
U2 a thrust difference in N; the c gains do not depend on that choice). Derivation
(roll; the others are the same with (c3, c4), (c5, c6))::

    e1 = x1d - x1                          V1 = e1^2/2
    alpha1 = x1d' + c1 e1                  (virtual control for x2)
    e2 = x2 - alpha1 = x2 - x1d' - c1 e1
    V1' = e1 (x1d' - x2) = e1 (-e2 - c1 e1) = -c1 e1^2 - e1 e2
    V2 = V1 + e2^2/2
    V2' = -c1 e1^2 - e1 e2 + e2 (x2' - alpha1'),  alpha1' = x1d'' + c1 (x1d' - x2)
                                                         = x1d'' - c1 (e2 + c1 e1)
    choose x2' - alpha1' = e1 - c2 e2  =>  V2' = -c1 e1^2 - c2 e2^2 < 0
    =>  b1 U2 = e1 - c2 e2 - a1 q r - a2 q Omega_r + x1d'' - c1 (c1 e1 + e2)
    with x1d'' = 0:  U2 = (1/b1) [e1 - a1 x4 x6 - a2 x4 Omega_r - c2 e2 - c1 (c1 e1 + e2)]

which is the seed's equation, signs included. The error dynamics are
``e1' = -c1 e1 - e2, e2' = e1 - c2 e2``: characteristic polynomial
``s^2 + (c1 + c2) s + (c1 c2 + 1)``, poles close to -c1 and -c2; at hover the law is a
PD with ``P = 1 + c1 c2`` and ``D = c1 + c2`` (rad/s^2 per rad, per rad/s). Desired
Euler-angle rates are zero except the yaw-rate feed-forward; desired accelerations zero.
Output: body torque, N m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .pid import Pid, PidGains

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
_PI = math.pi
_TWO_PI = 2.0 * math.pi


def wrap_pi(a: float) -> float:
    if -_PI <= a < _PI:
        return a
    return (a + _PI) % _TWO_PI - _PI


def quat_to_euler(q: Quat) -> Vec3:
    """ZYX Euler angles (roll, pitch, yaw) of a unit quaternion."""
    w, x, y, z = q
    sp = 2.0 * (w * y - z * x)
    sp = 1.0 if sp > 1.0 else (-1.0 if sp < -1.0 else sp)
    return (math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)), math.asin(sp),
            math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def euler_to_quat(roll: float, pitch: float, yaw: float) -> Quat:
    cr, sr = math.cos(roll * 0.5), math.sin(roll * 0.5)
    cp, sp = math.cos(pitch * 0.5), math.sin(pitch * 0.5)
    cy, sy = math.cos(yaw * 0.5), math.sin(yaw * 0.5)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def euler_rates(roll: float, pitch: float, rates: Vec3) -> Vec3:
    """Euler-angle rates (roll', pitch', yaw') from body rates (p, q, r): W^-1 omega."""
    p, q, r = rates
    sr, cr = math.sin(roll), math.cos(roll)
    cp = math.cos(pitch)
    if -1e-6 < cp < 1e-6:
        cp = 1e-6
    t = q * sr + r * cr
    return (p + t * math.sin(pitch) / cp, q * cr - r * sr, t / cp)


# ===================================================================================== mode 0
@dataclass(frozen=True, slots=True)
class AttitudeGains:
    p: Vec3 = (6.5, 6.5, 2.8)
    yaw_weight: float = 0.4
    rate_max: Vec3 = (math.radians(220.0), math.radians(220.0), math.radians(200.0))

    @classmethod
    def from_params(cls, params) -> "AttitudeGains":
        return cls((params["MC_ROLL_P"], params["MC_PITCH_P"], params["MC_YAW_P"]),
                   params["MC_YAW_WEIGHT"],
                   (math.radians(params["MC_ROLLRATE_MAX"]), math.radians(params["MC_PITCHRATE_MAX"]),
                    math.radians(params["MC_YAWRATE_MAX"])))


class AttitudeController:
    """PX4 AttitudeControl::update: attitude (and yaw-rate feed-forward) -> body-rate setpoint."""

    __slots__ = ("gains", "_kx", "_ky", "_kz", "_yw", "_lx", "_ly", "_lz")

    def __init__(self, gains: AttitudeGains = AttitudeGains()):
        self.set_gains(gains)

    def set_gains(self, g: AttitudeGains) -> None:
        self.gains = g
        self._yw = min(1.0, max(0.0, g.yaw_weight))
        self._kx, self._ky = g.p[0], g.p[1]
        self._kz = g.p[2] / self._yw if self._yw > 1e-4 else g.p[2]
        self._lx, self._ly, self._lz = g.rate_max

    def reset(self) -> None:  # stateless
        pass

    def update(self, q: Quat, qd: Quat, yawspeed_ff: float = 0.0) -> Vec3:
        w, x, y, z = q
        dw, dx, dy, dz = qd
        # body z axes in world: third column of R(q), R(qd)
        ex, ey, ez = 2.0 * (x * z + w * y), 2.0 * (y * z - w * x), w * w - x * x - y * y + z * z
        fx, fy, fz = 2.0 * (dx * dz + dw * dy), 2.0 * (dy * dz - dw * dx), dw * dw - dx * dx - dy * dy + dz * dz
        # qd_red = shortest rotation from e_z to e_z_d (world frame)
        cx, cy, cz = ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx
        dot = ex * fx + ey * fy + ez * fz
        if cx * cx + cy * cy + cz * cz < 1e-10 and dot < 0.0:
            # opposite thrust directions: PX4 falls back to the full desired attitude
            rw, rx, ry, rz = dw, dx, dy, dz
        else:
            rw = dot + math.sqrt((ex * ex + ey * ey + ez * ez) * (fx * fx + fy * fy + fz * fz))
            n = 1.0 / math.sqrt(rw * rw + cx * cx + cy * cy + cz * cz)
            rw, rx, ry, rz = rw * n, cx * n, cy * n, cz * n
            if abs(rx) > 1.0 - 1e-5 or abs(ry) > 1.0 - 1e-5:
                rw, rx, ry, rz = dw, dx, dy, dz
            else:
                # qd_red *= q
                rw, rx, ry, rz = (rw * w - rx * x - ry * y - rz * z, rw * x + rx * w + ry * z - rz * y,
                                  rw * y - rx * z + ry * w + rz * x, rw * z + rx * y - ry * x + rz * w)
        # q_mix = qd_red^-1 * qd, canonical
        mw = rw * dw + rx * dx + ry * dy + rz * dz
        mz = rw * dz - rx * dy + ry * dx - rz * dw
        if mw < 0.0:
            mw, mz = -mw, -mz
        mw = 1.0 if mw > 1.0 else mw
        mz = 1.0 if mz > 1.0 else (-1.0 if mz < -1.0 else mz)
        yw = self._yw
        aw, az = math.cos(yw * math.acos(mw)), math.sin(yw * math.asin(mz))
        # qd = qd_red * (aw, 0, 0, az)
        qw, qx, qy, qz = rw * aw - rz * az, rx * aw + ry * az, ry * aw - rx * az, rz * aw + rw * az
        # qe = q^-1 * qd; e = 2 * canonical(qe).xyz
        ew = w * qw + x * qx + y * qy + z * qz
        exx = w * qx - x * qw - y * qz + z * qy
        eyy = w * qy + x * qz - y * qw - z * qx
        ezz = w * qz - x * qy + y * qx - z * qw
        s = 2.0 if ew >= 0.0 else -2.0
        rx_ = s * exx * self._kx
        ry_ = s * eyy * self._ky
        rz_ = s * ezz * self._kz
        if yawspeed_ff != 0.0 and yawspeed_ff == yawspeed_ff:
            # world z in body: third row of R(q)
            rx_ += 2.0 * (x * z - w * y) * yawspeed_ff
            ry_ += 2.0 * (y * z + w * x) * yawspeed_ff
            rz_ += (w * w - x * x - y * y + z * z) * yawspeed_ff
        lx, ly, lz = self._lx, self._ly, self._lz
        return (lx if rx_ > lx else (-lx if rx_ < -lx else rx_),
                ly if ry_ > ly else (-ly if ry_ < -ly else ry_),
                lz if rz_ > lz else (-lz if rz_ < -lz else rz_))


# ===================================================================================== mode 1
@dataclass(frozen=True, slots=True)
class EulerPidGains:
    p: Vec3 = (150.0, 150.0, 36.0)       # rad/s^2 per rad
    i: Vec3 = (10.0, 10.0, 3.0)          # rad/s^2 per rad s
    d: Vec3 = (22.0, 22.0, 12.0)         # rad/s^2 per rad/s
    int_lim: float = 30.0                # rad/s^2
    inertia: Vec3 = (4.856e-3, 4.856e-3, 8.801e-3)

    @classmethod
    def from_params(cls, params) -> "EulerPidGains":
        return cls((params["EUL_ROLL_P"], params["EUL_PITCH_P"], params["EUL_YAW_P"]),
                   (params["EUL_ROLL_I"], params["EUL_PITCH_I"], params["EUL_YAW_I"]),
                   (params["EUL_ROLL_D"], params["EUL_PITCH_D"], params["EUL_YAW_D"]), params["EUL_I_LIM"],
                   (params["VEH_IXX"], params["VEH_IYY"], params["VEH_IZZ"]))


class EulerPidController:
    """Seed 002 eqs. 18-20 (seed 000's attitude PID): Euler-angle errors -> body torque (N m)."""

    __slots__ = ("gains", "pids", "_I", "sat_pos", "sat_neg")

    def __init__(self, gains: EulerPidGains = EulerPidGains()):
        self.pids = tuple(Pid(PidGains(1.0)) for _ in range(3))
        self.sat_pos = (False, False, False)
        self.sat_neg = (False, False, False)
        self.set_gains(gains)

    def set_gains(self, g: EulerPidGains) -> None:
        self.gains = g
        self._I = g.inertia
        for j in range(3):
            self.pids[j].set_gains(PidGains(g.p[j], g.i[j], g.d[j], 0.0, g.int_lim))

    def reset(self) -> None:
        for p in self.pids:
            p.reset()

    def set_saturation(self, sat_pos, sat_neg) -> None:
        self.sat_pos, self.sat_neg = sat_pos, sat_neg

    def update(self, qd: Quat, euler: Vec3, rates: Vec3, dt: float, yawspeed_ff: float = 0.0,
               landed: bool = False) -> Vec3:
        rd, pd, yd = quat_to_euler(qd)
        r, p, y = euler
        er = euler_rates(r, p, rates)
        ff = yawspeed_ff if yawspeed_ff == yawspeed_ff else 0.0
        sp_, sn_ = self.sat_pos, self.sat_neg
        I = self._I
        integ = not landed
        p0, p1, p2 = self.pids
        return (I[0] * p0.update(rd, r, dt, sp_[0], sn_[0], er[0], 0.0, integ),
                I[1] * p1.update(pd, p, dt, sp_[1], sn_[1], er[1], 0.0, integ),
                I[2] * p2.update(y + wrap_pi(yd - y), y, dt, sp_[2], sn_[2], er[2], ff, integ))


# ===================================================================================== mode 2
@dataclass(frozen=True, slots=True)
class BacksteppingGains:
    c: tuple[float, float, float, float, float, float] = (8.0, 20.0, 8.0, 20.0, 4.0, 14.0)
    inertia: Vec3 = (4.856e-3, 4.856e-3, 8.801e-3)
    jr: float = 3.357e-5

    @classmethod
    def from_params(cls, params) -> "BacksteppingGains":
        return cls((params["BS_C1"], params["BS_C2"], params["BS_C3"], params["BS_C4"], params["BS_C5"],
                    params["BS_C6"]),
                   (params["VEH_IXX"], params["VEH_IYY"], params["VEH_IZZ"]), params["VEH_JR"])


class BacksteppingController:
    """Seed 000's backstepping attitude law (derivation in the module docstring) -> torque (N m)."""

    __slots__ = ("gains", "_c", "_I", "_a")

    def __init__(self, gains: BacksteppingGains = BacksteppingGains()):
        self.set_gains(gains)

    def set_gains(self, g: BacksteppingGains) -> None:
        self.gains = g
        self._c = g.c
        ix, iy, iz = g.inertia
        self._I = g.inertia
        self._a = ((iy - iz) / ix, g.jr / ix, (iz - ix) / iy, -g.jr / iy, (ix - iy) / iz)

    def reset(self) -> None:  # stateless
        pass

    def update(self, qd: Quat, euler: Vec3, rates: Vec3, omega_r: float = 0.0,
               yawspeed_ff: float = 0.0) -> Vec3:
        rd, pd, yd = quat_to_euler(qd)
        r, p, y = euler
        x2, x4, x6 = rates
        c1, c2, c3, c4, c5, c6 = self._c
        a1, a2, a3, a4, a5 = self._a
        ix, iy, iz = self._I
        ff = yawspeed_ff if yawspeed_ff == yawspeed_ff else 0.0
        e1 = rd - r
        e2 = x2 - c1 * e1
        e3 = pd - p
        e4 = x4 - c3 * e3
        e5 = wrap_pi(yd - y)
        e6 = x6 - ff - c5 * e5
        return (ix * (e1 - a1 * x4 * x6 - a2 * x4 * omega_r - c2 * e2 - c1 * (c1 * e1 + e2)),
                iy * (e3 - a3 * x2 * x6 - a4 * x2 * omega_r - c4 * e4 - c3 * (c3 * e3 + e4)),
                iz * (e5 - a5 * x2 * x4 - c6 * e6 - c5 * (c5 * e5 + e6)))
