"""The follow-target mode's estimate of the target: position, velocity, acceleration from FOLLOW_TARGET reports.

PX4's TargetEstimator: an alpha-beta-gamma filter in the local NED frame. Between reports it
predicts (constant acceleration); a report updates it with gains from FLW_TGT_RS (the
responsiveness, clamped to 0.1..1; beta = RS^(1/3): G = 1 - beta^3, H = 1.5 (1-beta)^2 (1+beta),
K = 0.5 (1-beta)^3 for position, beta_v = 0.9 beta: G = 1 - beta_v^2, H = (1-beta_v)^2 for velocity).
A position is fused at most every 0.5 s and a velocity every 0.1 s, and only when it changed (or
twice that long has passed): ground stations repeat one GPS fix several times a second. The first
report initialises it. When no report came for 3 s the target is considered stationary where it
was last seen (velocity and acceleration zeroed) - the vehicle holds its follow point. Times are
vehicle times; reports are stamped on arrival, as PX4 does.
"""

from __future__ import annotations

import math

STALE_US = 3_000_000
POS_FUSION_MIN_US = 500_000
VEL_FUSION_MIN_US = 100_000
ACCEL_SATURATION_M_S2 = 20.0
_NAN3 = (math.nan, math.nan, math.nan)


def _finite3(v) -> bool:
    return all(x == x and abs(x) != math.inf for x in v)


def gains(responsiveness: float):
    """(G_p, H_p, K_p, G_v, H_v) for FLW_TGT_RS."""
    rs = min(max(responsiveness, 0.1), 1.0)
    b = rs ** (1.0 / 3.0)
    bv = 0.9 * b
    return (1.0 - b ** 3, 1.5 * (1.0 - b) ** 2 * (1.0 + b), 0.5 * (1.0 - b) ** 3, 1.0 - bv * bv, (1.0 - bv) ** 2)


class TargetEstimator:
    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self.pos = self.vel = self.acc = _NAN3
        self.last_report_us = -1
        self.pos_fused_us = self.vel_fused_us = -1
        self.pos_old = self.vel_old = _NAN3
        self.seen = None  # the report count last taken

    @property
    def valid(self) -> bool:
        return _finite3(self.pos) and _finite3(self.vel) and _finite3(self.acc)

    def stale(self, t_us: int) -> bool:
        return self.last_report_us < 0 or t_us - self.last_report_us >= STALE_US

    def predict(self, dt: float) -> None:
        if not self.valid:
            return
        p, v, a = self.pos, self.vel, self.acc
        self.pos = tuple(p[i] + v[i] * dt + 0.5 * a[i] * dt * dt for i in range(3))
        self.vel = tuple(v[i] + a[i] * dt for i in range(3))

    def update(self, t_us: int, dt: float, report, pos_ned, rs: float) -> None:
        """One tick: predict by `dt`, fuse `report` (a FollowTargetSample, `pos_ned` its position in the
        local frame) if it is new, zero the motion once stale."""
        self.predict(dt)
        if pos_ned is not None and report.count != self.seen and report.time_us > self.last_report_us:
            self.seen = report.count
            self._measure(report.time_us, pos_ned, report.vel_ned_m_s, gains(rs))
        if self.valid and self.stale(t_us):
            self.vel = (0.0, 0.0, 0.0)
            self.acc = (0.0, 0.0, 0.0)
        if not (_finite3(self.pos) or self.last_report_us < 0):
            self.reset()

    def _fusable(self, meas, old, fused_us: int, min_us: int, t_us: int) -> bool:
        if not _finite3(meas):
            return False
        changed = not _finite3(old) or math.dist(meas, old) > 2.0 * 1.2e-7
        return (fused_us < 0 or t_us - fused_us > min_us) and (changed or fused_us < 0 or t_us - fused_us > 2 * min_us)

    def _measure(self, t_us: int, pos, vel, g) -> None:
        gp, hp, kp, gv, hv = g
        if self.last_report_us < 0 and _finite3(pos):
            self.pos = tuple(pos)
            self.vel = tuple(vel) if _finite3(vel) else (0.0, 0.0, 0.0)
            self.acc = (0.0, 0.0, 0.0)
            self.pos_old, self.vel_old = tuple(pos), tuple(vel)
        if _finite3(pos):
            self.last_report_us = t_us
        if self._fusable(pos, self.pos_old, self.pos_fused_us, POS_FUSION_MIN_US, t_us):
            dtu = min(max((t_us - self.pos_fused_us) * 1e-6 if self.pos_fused_us >= 0 else 1e-3, 1e-3), 20.0)
            self.pos_fused_us = t_us
            inn = tuple(pos[i] - self.pos[i] for i in range(3))
            self.pos = tuple(self.pos[i] + gp * inn[i] for i in range(3))
            self.vel = tuple(self.vel[i] + hp / dtu * inn[i] for i in range(3))
            self.acc = tuple(self.acc[i] + 2.0 * kp / (dtu * dtu) * inn[i] for i in range(3))
            self.pos_old = tuple(pos)
        if self.valid and self._fusable(vel, self.vel_old, self.vel_fused_us, VEL_FUSION_MIN_US, t_us):
            dtu = min(max((t_us - self.vel_fused_us) * 1e-6 if self.vel_fused_us >= 0 else 1e-3, 1e-3), 20.0)
            self.vel_fused_us = t_us
            inn = tuple(vel[i] - self.vel[i] for i in range(3))
            self.vel = tuple(self.vel[i] + gv * inn[i] for i in range(3))
            self.acc = tuple(self.acc[i] + hv / dtu * inn[i] for i in range(3))
            self.vel_old = tuple(vel)
        n = math.sqrt(sum(a * a for a in self.acc)) if _finite3(self.acc) else 0.0
        if n > ACCEL_SATURATION_M_S2:
            self.acc = tuple(a * ACCEL_SATURATION_M_S2 / n for a in self.acc)
