"""Calibration applied to every sample, as PX4's sensors module does before the estimator.

    accel = R_board ((raw - CAL_ACC0_*OFF) * CAL_ACC0_*SCALE)
    gyro  = R_board (raw - CAL_GYRO0_*OFF)
    mag   = R_board (S (raw - CAL_MAG0_*OFF)),  S = CAL_MAG0 scales on the diagonal, ODIAG off it
    R_board = DCM of (SENS_BOARD_X_OFF, SENS_BOARD_Y_OFF, SENS_BOARD_Z_OFF) (roll, pitch, yaw, deg)

With every parameter at its default the sample passes untouched (the same object), so an
uncalibrated vehicle flies bit-identically to one without this stage.
"""

from __future__ import annotations

import math
from dataclasses import replace


def board_rotation(roll_deg: float, pitch_deg: float, yaw_deg: float) -> tuple:
    """Body-from-sensor rotation (ZYX Euler angles), rows of a 3x3 matrix."""
    r, p, y = math.radians(roll_deg), math.radians(pitch_deg), math.radians(yaw_deg)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return ((cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy),
            (cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy),
            (-sp, sr * cp, cr * cp))


def _mul(m, v):
    x, y, z = v
    return (m[0][0] * x + m[0][1] * y + m[0][2] * z, m[1][0] * x + m[1][1] * y + m[1][2] * z,
            m[2][0] * x + m[2][1] * y + m[2][2] * z)


class SensorCorrection:
    def __init__(self, params):
        p = params
        self.acc_off = tuple(p[f"CAL_ACC0_{a}OFF"] for a in "XYZ")
        self.acc_scale = tuple(p[f"CAL_ACC0_{a}SCALE"] for a in "XYZ")
        self.gyro_off = tuple(p[f"CAL_GYRO0_{a}OFF"] for a in "XYZ")
        self.mag_off = tuple(p[f"CAL_MAG0_{a}OFF"] for a in "XYZ")
        sx, sy, sz = (p[f"CAL_MAG0_{a}SCALE"] for a in "XYZ")
        oxy, oxz, oyz = (p[f"CAL_MAG0_{a}ODIAG"] for a in "XYZ")  # PX4: X = xy, Y = xz, Z = yz
        self.mag_scale = ((sx, oxy, oxz), (oxy, sy, oyz), (oxz, oyz, sz))
        board = tuple(p[f"SENS_BOARD_{a}_OFF"] for a in "XYZ")
        self.board = None if board == (0.0, 0.0, 0.0) else board_rotation(*board)
        self.identity = (self.acc_off == (0.0, 0.0, 0.0) and self.acc_scale == (1.0, 1.0, 1.0)
                         and self.gyro_off == (0.0, 0.0, 0.0) and self.mag_off == (0.0, 0.0, 0.0)
                         and self.mag_scale == ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
                         and self.board is None)

    def apply(self, s):
        """The calibrated copy of a SensorSample (the sample itself when nothing is calibrated)."""
        if self.identity:
            return s
        ax, ay, az = s.accel_frd_m_s2
        ox, oy, oz = self.acc_off
        kx, ky, kz = self.acc_scale
        acc = ((ax - ox) * kx, (ay - oy) * ky, (az - oz) * kz)
        gx, gy, gz = s.gyro_frd_rad_s
        bx, by, bz = self.gyro_off
        gyro = (gx - bx, gy - by, gz - bz)
        mx, my, mz = s.mag_frd_gauss
        hx, hy, hz = self.mag_off
        mag = _mul(self.mag_scale, (mx - hx, my - hy, mz - hz))
        b = self.board
        if b is not None:
            acc, gyro, mag = _mul(b, acc), _mul(b, gyro), _mul(b, mag)
        return replace(s, accel_frd_m_s2=acc, gyro_frd_rad_s=gyro, mag_frd_gauss=mag)
