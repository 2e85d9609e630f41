"""PX4's multicopter rate controller (RateControl): body-rate PID -> normalized torque.

Per axis (roll, pitch, yaw)::

    torque = K*P*e + I - K*D*lowpass(d rate/dt) + FF*rate_sp,    e = rate_sp - rate
    I     += K*I_gain * i_factor(e) * e * dt     (not while landed; clamped to +-INT_LIM;
                                                  stopped in a saturated direction)

with PX4's I-factor ``max(0, 1 - (e / 400 deg/s)^2)``, the derivative on the measured
rate filtered at IMU_DGYRO_CUTOFF, and the allocator's saturation flags of the previous
step for anti-windup (``set_saturation``). The torque is in PX4's normalized units
(``fcu/control/mixer.py``), so PX4-typical gains (P ~ 0.15) are in the right range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .pid import Pid, PidGains

Vec3 = tuple[float, float, float]
_I_ERR_SCALE = math.radians(400.0)


@dataclass(frozen=True, slots=True)
class RateGains:
    p: Vec3
    i: Vec3
    d: Vec3
    ff: Vec3 = (0.0, 0.0, 0.0)
    int_lim: Vec3 = (0.3, 0.3, 0.3)
    d_cutoff_hz: float = 30.0

    @classmethod
    def from_params(cls, params) -> "RateGains":
        kr, kp, ky = params["MC_ROLLRATE_K"], params["MC_PITCHRATE_K"], params["MC_YAWRATE_K"]
        return cls((kr * params["MC_ROLLRATE_P"], kp * params["MC_PITCHRATE_P"], ky * params["MC_YAWRATE_P"]),
                   (kr * params["MC_ROLLRATE_I"], kp * params["MC_PITCHRATE_I"], ky * params["MC_YAWRATE_I"]),
                   (kr * params["MC_ROLLRATE_D"], kp * params["MC_PITCHRATE_D"], ky * params["MC_YAWRATE_D"]),
                   (params["MC_ROLLRATE_FF"], params["MC_PITCHRATE_FF"], params["MC_YAWRATE_FF"]),
                   (params["MC_RR_INT_LIM"], params["MC_PR_INT_LIM"], params["MC_YR_INT_LIM"]),
                   params["IMU_DGYRO_CUTOFF"])

    def axis(self, j: int) -> PidGains:
        return PidGains(self.p[j], self.i[j], self.d[j], self.ff[j], self.int_lim[j],
                        math.inf, self.d_cutoff_hz, _I_ERR_SCALE)


class RateController:
    __slots__ = ("gains", "pids", "sat_pos", "sat_neg")

    def __init__(self, gains: RateGains):
        self.gains = gains
        self.pids = tuple(Pid(gains.axis(j)) for j in range(3))
        self.sat_pos = (False, False, False)
        self.sat_neg = (False, False, False)

    def set_gains(self, gains: RateGains) -> None:
        self.gains = gains
        for j in range(3):
            self.pids[j].set_gains(gains.axis(j))

    def reset(self) -> None:
        """Zero the integrators and derivative history (PX4 does this while disarmed)."""
        for p in self.pids:
            p.reset()

    @property
    def integral(self) -> Vec3:
        return (self.pids[0].integral, self.pids[1].integral, self.pids[2].integral)

    def set_saturation(self, sat_pos, sat_neg) -> None:
        """Allocator flags (per axis): more (pos) / less (neg) torque is not available."""
        self.sat_pos = sat_pos
        self.sat_neg = sat_neg

    def update(self, rates_sp: Vec3, rates: Vec3, dt: float, landed: bool = False) -> Vec3:
        """Body rates setpoint and measurement (rad/s, FRD) -> normalized torque."""
        sp_, sn_ = self.sat_pos, self.sat_neg
        p0, p1, p2 = self.pids
        integ = not landed
        return (p0.update(rates_sp[0], rates[0], dt, sp_[0], sn_[0], None, 0.0, integ),
                p1.update(rates_sp[1], rates[1], dt, sp_[1], sn_[1], None, 0.0, integ),
                p2.update(rates_sp[2], rates[2], dt, sp_[2], sn_[2], None, 0.0, integ))
