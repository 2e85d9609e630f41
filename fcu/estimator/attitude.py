"""Attitude: a quaternion complementary filter (Mahony; PX4's former attitude_estimator_q).

    omega = gyro - bias + w_acc * (a_meas x a_pred) + w_mag * R^T (0, 0, -yaw_err)
    bias' = -w_gyro_bias * (the two correction terms), while turning slower than 10 deg/s
with a_meas the accelerometer direction (less the GPS-measured linear acceleration when
ATT_ACC_COMP), a_pred the body "up" predicted by the attitude, used only while |a| is within
ACC_GATE of g; yaw_err is the heading of the magnetometer rotated to NED and projected on the
horizontal plane, less the declination: it acts on yaw alone.

Fast start: roll/pitch from the first accelerometer sample, yaw from the first magnetometer
sample. Then ALIGN_S of alignment with a high correction gain (ALIGN_W) while the gyro bias is
the running mean of the gyro, as long as the vehicle is static (else it stays 0 and is learnt
after alignment); after that the configured weights. A vehicle that starts turning faster than
IN_FLIGHT_RATE (a start in flight: nothing on the ground turns so at power-up) gets no alignment:
in flight the accelerometer reads the thrust, not gravity, so a high gain on it would pull the
attitude to "level"; the configured weights (and ATT_ACC_COMP's GPS-measured acceleration) apply
from the first sample.
q is body -> NED, scalar first; R is its rotation matrix, kept in step with q.
"""

from __future__ import annotations

from math import asin, atan2, cos, pi, radians, sin, sqrt

G = 9.80665
ALIGN_S = 0.5        # alignment after (re)initialisation
ALIGN_W = 10.0       # correction gain while aligning, 1/s (time constant 0.1 s)
ACC_GATE = 0.2       # tilt correction only while | |a| - g | < ACC_GATE * g
SPIN_MAX = 0.175     # rad/s: gyro bias learning only below this rate (as attitude_estimator_q)
STATIC_DEV = 0.05    # rad/s: alignment is static while the gyro stays this close to its mean
ALIGN_REF_S = 0.2    # ... and the attitude turns less than these from this time to the end:
COS_STATIC_TILT = cos(radians(0.35))  # (about 5 sigma of the aligning tilt noise, sim's IMU)
STATIC_YAW = radians(1.0)             # (about 5 sigma of the aligning yaw noise, sim's mag)
TWO_PI = 2.0 * pi
IN_FLIGHT_RATE = 0.5  # rad/s at the first sample: a start in flight, no alignment


class AttitudeFilter:
    __slots__ = ("qw", "qx", "qy", "qz", "r00", "r01", "r02", "r10", "r11", "r12", "r20", "r21", "r22",
                 "bx", "by", "bz", "wx", "wy", "wz", "lin_n", "lin_e", "lin_d", "comp",
                 "initialised", "yaw_initialised", "aligning", "align_left_s", "_static",
                 "_n_static", "_ref", "_sgx", "_sgy", "_sgz", "_kp_acc", "_kp_mag", "_ki",
                 "_w_acc", "_w_mag", "_w_bias", "_bias_max", "_decl", "_lo2", "_hi2")

    def __init__(self, cfg):
        self._lo2 = (G * (1.0 - ACC_GATE)) ** 2
        self._hi2 = (G * (1.0 + ACC_GATE)) ** 2
        self.reset()
        self.configure(cfg)

    def configure(self, cfg) -> None:
        """New tuning, state kept; after alignment the new weights apply at once."""
        self._w_acc = cfg.w_acc
        self._w_mag = cfg.w_mag
        self._w_bias = cfg.w_gyro_bias
        self._bias_max = cfg.bias_max_rad_s
        self._decl = cfg.mag_decl_rad
        if self.initialised and not self.aligning:
            self._kp_acc, self._kp_mag, self._ki = self._w_acc, self._w_mag, self._w_bias

    def reset(self) -> None:
        self.initialised = False
        self.yaw_initialised = False
        self.aligning = False
        self._set_euler(0.0, 0.0, 0.0)
        self.bx = self.by = self.bz = 0.0
        self.wx = self.wy = self.wz = 0.0
        self.lin_n = self.lin_e = self.lin_d = 0.0
        self.comp = False
        self.align_left_s = 0.0
        self._static = True
        self._n_static = 0
        self._ref = (0.0, 0.0, 1.0, 0.0)
        self._sgx = self._sgy = self._sgz = 0.0
        self._kp_acc, self._kp_mag, self._ki = ALIGN_W, ALIGN_W, 0.0

    # -- initialisation -------------------------------------------------------------------------
    def init(self, accel, mag, gyro=(0.0, 0.0, 0.0)) -> None:
        """Roll/pitch from specific force (at rest it points up), yaw from `mag` if not None;
        no alignment if `gyro` says the vehicle is turning fast (a start in flight)."""
        ax, ay, az = accel
        roll = atan2(-ay, -az)
        pitch = atan2(ax, sqrt(ay * ay + az * az))
        self._set_euler(roll, pitch, 0.0)
        self.initialised = True
        gx, gy, gz = gyro
        if gx * gx + gy * gy + gz * gz > IN_FLIGHT_RATE * IN_FLIGHT_RATE:
            self.aligning = False
            self._static = False
            self.align_left_s = 0.0
            self._kp_acc, self._kp_mag, self._ki = self._w_acc, self._w_mag, self._w_bias
        else:
            self.aligning = True
            self.align_left_s = ALIGN_S
            self._kp_acc, self._kp_mag, self._ki = ALIGN_W, ALIGN_W, 0.0
        if mag is not None:
            self.init_yaw(mag)

    def init_yaw(self, mag) -> None:
        """Keep roll/pitch, take yaw from the magnetometer (tilt-compensated)."""
        hx, hy = self._mag_horizontal(mag)
        if not hx * hx + hy * hy >= 1e-8:  # (also NaN)
            return
        roll = atan2(self.r21, self.r22)
        pitch = asin(max(-1.0, min(1.0, -self.r20)))
        yaw = atan2(self.r10, self.r00) + self._decl - atan2(hy, hx)
        self._set_euler(roll, pitch, yaw)
        self.yaw_initialised = True

    def set_linear_accel(self, an: float, ae: float, ad: float) -> None:
        """NED linear acceleration (from GPS) to remove from the accelerometer; zeros disable."""
        self.lin_n, self.lin_e, self.lin_d = an, ae, ad
        self.comp = an != 0.0 or ae != 0.0 or ad != 0.0

    # -- the step ---------------------------------------------------------------------------------
    def update(self, dt: float, ax: float, ay: float, az: float, gx: float, gy: float, gz: float,
               mag, mag_dt: float) -> None:
        """One IMU step of dt > 0 seconds; `mag` is a new magnetometer sample or None."""
        r20, r21, r22 = self.r20, self.r21, self.r22
        if self.comp:  # accel - R^T a_lin: what gravity alone would read
            ln, le, ld = self.lin_n, self.lin_e, self.lin_d
            ax -= self.r00 * ln + self.r10 * le + r20 * ld
            ay -= self.r01 * ln + self.r11 * le + r21 * ld
            az -= self.r02 * ln + self.r12 * le + r22 * ld
        n2 = ax * ax + ay * ay + az * az
        acc_ok = self._lo2 < n2 < self._hi2
        if acc_ok:  # (a/|a|) x (-R^T e_down) = (R^T e_down) x a / |a|
            k = self._kp_acc / sqrt(n2)
            ex = (r21 * az - r22 * ay) * k
            ey = (r22 * ax - r20 * az) * k
            ez = (r20 * ay - r21 * ax) * k
        else:
            ex = ey = ez = 0.0
        if mag is not None:
            if not self.yaw_initialised:
                self.init_yaw(mag)
                r20, r21, r22 = self.r20, self.r21, self.r22
            else:
                hx, hy = self._mag_horizontal(mag)
                if hx * hx + hy * hy > 1e-8:  # (False for NaN)
                    err = atan2(hy, hx) - self._decl
                    if err > pi:
                        err -= TWO_PI
                    elif err < -pi:
                        err += TWO_PI
                    k = -self._kp_mag * err * (mag_dt / dt)  # the whole interval's correction now
                    ex += r20 * k
                    ey += r21 * k
                    ez += r22 * k
        bx, by, bz = self.bx, self.by, self.bz
        if self.aligning:
            bx, by, bz = self._align(dt, gx, gy, gz, acc_ok)
        elif self._ki > 0.0:
            wx, wy, wz = gx - bx, gy - by, gz - bz
            if wx * wx + wy * wy + wz * wz < SPIN_MAX * SPIN_MAX:
                ki = self._ki * dt
                m = self._bias_max
                bx = min(m, max(-m, bx - ex * ki))
                by = min(m, max(-m, by - ey * ki))
                bz = min(m, max(-m, bz - ez * ki))
                self.bx, self.by, self.bz = bx, by, bz
        wx, wy, wz = gx - bx, gy - by, gz - bz
        self.wx, self.wy, self.wz = wx, wy, wz
        # q <- q + q (x) (0, omega) dt / 2, normalised
        hdt = 0.5 * dt
        cx, cy, cz = (wx + ex) * hdt, (wy + ey) * hdt, (wz + ez) * hdt
        qw, qx, qy, qz = self.qw, self.qx, self.qy, self.qz
        w = qw - qx * cx - qy * cy - qz * cz
        x = qx + qw * cx + qy * cz - qz * cy
        y = qy + qw * cy - qx * cz + qz * cx
        z = qz + qw * cz + qx * cy - qy * cx
        s = 1.0 / sqrt(w * w + x * x + y * y + z * z)
        self._set_q(w * s, x * s, y * s, z * s)

    def _align(self, dt, gx, gy, gz, acc_ok):
        """Alignment bookkeeping: the static gyro mean is the bias; returns the bias to use.

        Static: accel near g, every gyro sample within STATIC_DEV of the running mean (a rocking
        or handled vehicle fails this) and the attitude - which follows accel and mag closely
        while aligning - turned less than a threshold over the last ALIGN_S - ALIGN_REF_S: a
        slow steady rotation reads like a gyro bias, only the references tell them apart.
        """
        if self._static:
            n = self._n_static
            if n:
                dx, dy, dz = gx - self._sgx / n, gy - self._sgy / n, gz - self._sgz / n
                moving = dx * dx + dy * dy + dz * dz > STATIC_DEV * STATIC_DEV
            else:
                moving = False
            if acc_ok and not moving:
                n = self._n_static = n + 1
                self._sgx += gx
                self._sgy += gy
                self._sgz += gz
                m = self._bias_max
                self.bx = min(m, max(-m, self._sgx / n))
                self.by = min(m, max(-m, self._sgy / n))
                self.bz = min(m, max(-m, self._sgz / n))
            else:  # moved: no mean; learn the bias the slow way from here on
                self._static = False
                self.bx = self.by = self.bz = 0.0
        left = self.align_left_s
        self.align_left_s = left - dt
        if left > ALIGN_S - ALIGN_REF_S >= left - dt:
            self._ref = (self.r20, self.r21, self.r22, atan2(self.r10, self.r00))
        if left - dt <= 0.0:
            if self._static:
                x, y, z, yaw = self._ref
                dyaw = abs(atan2(self.r10, self.r00) - yaw)
                if (x * self.r20 + y * self.r21 + z * self.r22 < COS_STATIC_TILT
                        or min(dyaw, TWO_PI - dyaw) > STATIC_YAW):  # turned: motion, not bias
                    self._static = False
                    self.bx = self.by = self.bz = 0.0
            self.aligning = False
            self._kp_acc, self._kp_mag = self._w_acc, self._w_mag
            self._ki = self._w_bias
        return self.bx, self.by, self.bz

    # -- helpers ----------------------------------------------------------------------------------
    def _mag_horizontal(self, mag):
        """North and east components of the magnetometer reading rotated to NED."""
        mx, my, mz = mag
        return (self.r00 * mx + self.r01 * my + self.r02 * mz,
                self.r10 * mx + self.r11 * my + self.r12 * mz)

    def _set_euler(self, roll: float, pitch: float, yaw: float) -> None:
        cr, sr = cos(0.5 * roll), sin(0.5 * roll)
        cp, sp = cos(0.5 * pitch), sin(0.5 * pitch)
        cy, sy = cos(0.5 * yaw), sin(0.5 * yaw)
        self._set_q(cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                    cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)

    def _set_q(self, w: float, x: float, y: float, z: float) -> None:
        self.qw, self.qx, self.qy, self.qz = w, x, y, z
        x2, y2, z2 = x + x, y + y, z + z
        xx, yy, zz = x * x2, y * y2, z * z2
        xy, xz, yz = x * y2, x * z2, y * z2
        wx, wy, wz = w * x2, w * y2, w * z2
        self.r00, self.r01, self.r02 = 1.0 - yy - zz, xy - wz, xz + wy
        self.r10, self.r11, self.r12 = xy + wz, 1.0 - xx - zz, yz - wx
        self.r20, self.r21, self.r22 = xz - wy, yz + wx, 1.0 - xx - yy

    def euler(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) in rad, ZYX convention."""
        return (atan2(self.r21, self.r22), asin(max(-1.0, min(1.0, -self.r20))),
                atan2(self.r10, self.r00))
