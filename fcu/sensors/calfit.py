"""The calibration fits (pure): orientation of a still accelerometer, six-side accelerometer offsets and
scales, the magnetometer's ellipsoid, the board's level offset.

Units: m/s^2, gauss, degrees for the board offsets; body FRD. The accelerometer at rest
measures g along the body axis that points up: PX4's side names (calibration_routines.cpp)
are the side that faces down, from the accelerometer's reading:
    back [g, 0, 0] (tail down), front [-g, 0, 0], left [0, g, 0], right [0, -g, 0],
    up [0, 0, g] (upside down), down [0, 0, -g] (level).
"""

from __future__ import annotations

import math

G = 9.80665
SIDES = ("back", "front", "left", "right", "up", "down")  # PX4's detect_orientation order
# (axis, sign) of the reading that names each side
SIDE_AXIS = {"back": (0, 1), "front": (0, -1), "left": (1, 1), "right": (1, -1), "up": (2, 1), "down": (2, -1)}
# An attitude (roll, pitch in degrees) that puts each side down, for a simulated vehicle.
SIDE_POSE_DEG = {"back": (0.0, 90.0), "front": (0.0, -90.0), "left": (-90.0, 0.0), "right": (90.0, 0.0),
                 "up": (180.0, 0.0), "down": (0.0, 0.0)}
ACCEL_ERR = 5.0  # PX4 accel_err_thr: m/s^2 off the expected reading still counts as that side


def side_of(mean) -> str | None:
    """The side a mean accelerometer reading (m/s^2) rests on, or None (no axis near g)."""
    for side, (axis, sign) in SIDE_AXIS.items():
        if all(abs(mean[i] - (sign * G if i == axis else 0.0)) < ACCEL_ERR for i in range(3)):
            return side
    return None


def accel_offsets_scales(means: dict) -> tuple[tuple, tuple]:
    """From the mean reading on each of the six sides: per axis offset and scale with
    (raw - offset) * scale = true, i.e. +g and -g on the axis that points up / down."""
    off, scale = [], []
    for axis, (pos, neg) in enumerate((("back", "front"), ("left", "right"), ("up", "down"))):
        hi, lo = means[pos][axis], means[neg][axis]
        off.append(0.5 * (hi + lo))
        scale.append(2.0 * G / (hi - lo))
    return tuple(off), tuple(scale)


def mag_ellipsoid(samples) -> tuple[tuple, tuple, float]:
    """Axis-aligned ellipsoid through the samples (N x 3, gauss): offsets, scales (to the mean
    radius) and the RMS residual of |scale (sample - offset)| about that radius.

    Solves A x^2 + B y^2 + C z^2 + D x + E y + F z = 1 by least squares."""
    import numpy as np  # here, not at import: the firmware starts without numpy (first heartbeat)

    s = np.asarray(samples, dtype=float)
    if s.ndim != 2 or s.shape[1] != 3 or len(s) < 20:
        raise ValueError("need at least 20 three-axis samples")
    x, y, z = s[:, 0], s[:, 1], s[:, 2]
    m = np.column_stack((x * x, y * y, z * z, x, y, z))
    coef, *_ = np.linalg.lstsq(m, np.ones(len(s)), rcond=None)
    a = coef[:3]
    if np.any(a <= 0):
        raise ValueError("samples do not span an ellipsoid (rotate through more orientations)")
    center = -coef[3:] / (2.0 * a)
    gain = 1.0 + float(np.sum(a * center * center))
    radii = np.sqrt(gain / a)
    radius = float(np.cbrt(np.prod(radii)))
    scales = radius / radii
    r = np.linalg.norm((s - center) * scales, axis=1)
    rms = float(np.sqrt(np.mean((r - radius) ** 2)))
    return tuple(float(v) for v in center), tuple(float(v) for v in scales), rms


def level_offsets(roll_rad: float, pitch_rad: float, current_deg: tuple) -> tuple[float, float]:
    """SENS_BOARD_X/Y_OFF (deg) that make the measured attitude level: the measured roll and pitch
    composed with the rotation already applied (PX4 level_calibration), yaw ignored."""
    import numpy as np

    from .correction import board_rotation

    cur = np.array(board_rotation(current_deg[0], current_deg[1], 0.0))
    meas = np.array(board_rotation(math.degrees(roll_rad), math.degrees(pitch_rad), 0.0))
    r = cur @ meas
    pitch = -math.asin(max(-1.0, min(1.0, r[2, 0])))
    roll = math.atan2(r[2, 1], r[2, 2])
    return math.degrees(roll), math.degrees(pitch)
