r"""Seed 001's attitude controller (its controller.m): an angle-only PD or PID, ATT_CTRL_MODE 3.

controller.m drives the Euler angles to zero from their rates alone: ``err = Kd thetadot +
Kp integral`` (PD) with ``integral = int thetadot dt`` (the angle), ``- Ki integral2`` added for
the PID (``integral2 = int integral dt``), and ``err2inputs`` turns ``err`` into rotor speeds
whose torque is ``tau = -I err``: per axis an angular acceleration ``-err``. Its total thrust
is ``m g / (k cos(phi) cos(theta))``: the hover thrust divided by the tilt.

Here, per ZYX Euler angle with ``e = angle_d - angle`` (yaw wrapped) from the estimate and
``thetadot`` the Euler-angle rates of the gyro (``W^-1 omega``)::

    alpha = ANG_KP e + ANG_KI int(e) dt - ANG_KD (thetadot - thetadot_d)      tau = I alpha  (N m)

(``thetadot_d`` is zero but for the yaw-rate feed-forward.) With ``e = -theta`` this is the
seed's law, and the seed's printed ``- Ki integral2`` is ``ANG_KI = -5.5``: per axis the loop
``s^3 + Kd s^2 + Kp s + Ki`` (gains in rad/s^2 per rad, per rad s, per rad/s) is Hurwitz for
``ANG_KI = +5.5`` (``Kd Kp = 12 > 5.5``) and has a real root at +0.80 rad/s for -5.5 (the
constant term is negative): the likely reason the seed found its PID "unstable for unknown
reasons" (`closed_loop_poly`, `tests/fcu/control/test_angle_pid.py`). ``ANG_KI = 0`` is the PD.

The angles are the estimator's (controller.m integrates the exact rates of its own simulation;
a firmware has an attitude estimate). The integral is held while landed and in the direction
the allocator reports saturated, and limited to ANG_I_LIM (rad/s^2) - the seed's "minor
modifications to prevent integral wind-up". ``tilt_thrust`` is the seed's thrust rule; the chain
applies it where the setpoint's thrust is not the position controller's (which already
divides by the tilt).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .attitude import EulerPidController
from .pid import PidGains

Vec3 = tuple[float, float, float]
MIN_TILT_COS = 0.5  # the thrust rule's divisor is floored here (60 deg): at most twice the setpoint


@dataclass(frozen=True, slots=True)
class AnglePidGains:
    kp: float = 3.0                      # rad/s^2 per rad          (controller.m Kp)
    ki: float = 5.5                      # rad/s^2 per rad s        (controller.m Ki; 0 = its PD)
    kd: float = 4.0                      # rad/s^2 per rad/s        (controller.m Kd)
    int_lim: float = 30.0                # rad/s^2
    inertia: Vec3 = (4.856e-3, 4.856e-3, 8.801e-3)

    @classmethod
    def from_params(cls, params) -> "AnglePidGains":
        return cls(params["ANG_KP"], params["ANG_KI"], params["ANG_KD"], params["ANG_I_LIM"],
                   (params["VEH_IXX"], params["VEH_IYY"], params["VEH_IZZ"]))


def closed_loop_poly(kp: float, ki: float, kd: float) -> tuple[float, float, float, float]:
    """Coefficients of one axis' closed loop on a double integrator (highest power first):
    ``s^3 + kd s^2 + kp s + ki`` (``s^2 + kd s + kp`` times s when ki = 0)."""
    return (1.0, kd, kp, ki)


def tilt_thrust(thrust: float, roll: float, pitch: float) -> float:
    """controller.m's total thrust: the collective divided by cos(roll) cos(pitch), within [0, 1]."""
    c = math.cos(roll) * math.cos(pitch)
    t = thrust / (c if c > MIN_TILT_COS else MIN_TILT_COS)
    return 1.0 if t > 1.0 else (0.0 if t < 0.0 else t)


class AnglePidController(EulerPidController):
    """Seed 001's angle PD/PID: desired attitude, Euler angles and body rates -> body torque (N m).
    The Euler PID's law (attitude.py) with one gain set shared by the three axes."""

    __slots__ = ()

    def __init__(self, gains: AnglePidGains = AnglePidGains()):
        super().__init__(gains)

    def set_gains(self, g: AnglePidGains) -> None:
        self.gains = g
        self._I = g.inertia
        for p in self.pids:
            p.set_gains(PidGains(g.kp, g.ki, g.kd, 0.0, g.int_lim))
