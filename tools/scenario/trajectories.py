"""Reference trajectories a scenario can stream as offboard setpoints (position + velocity feed-forward).

`seed000`: seed 000's desired trajectory, reconstructed from its figure "desired trajectory"
(axis ticks X 0..30 m, Y 0..30 m, Z 0..8 m over 0..80 s) and Fig. 10 "forced yaw to 1": the
garbled text gives no formula, so (assumed) X and Y climb a staircase of 10 m steps, Z
two 4 m steps, yaw one step to 1 rad, each step a quintic (minimum-jerk) transition of
10 s. Times are seconds since the trajectory started; positions NED relative to the start.
"""

from __future__ import annotations

import math


def _quintic(tau: float, t0: float, dur: float, a: float, b: float) -> tuple[float, float]:
    """Position and velocity of a minimum-jerk move from a to b starting at t0 lasting dur."""
    if tau <= t0:
        return a, 0.0
    if tau >= t0 + dur:
        return b, 0.0
    s = (tau - t0) / dur
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    v = (30 * s**2 - 60 * s**3 + 30 * s**4) / dur
    return a + (b - a) * p, (b - a) * v


def _staircase(tau: float, steps) -> tuple[float, float]:
    pos, vel = steps[0][2], 0.0
    for t0, dur, a, b in steps:
        if tau >= t0:
            pos, vel = _quintic(tau, t0, dur, a, b)
    return pos, vel


SEED000_X = ((10.0, 10.0, 0.0, 10.0), (30.0, 10.0, 10.0, 20.0), (50.0, 10.0, 20.0, 30.0))
SEED000_Y = ((15.0, 10.0, 0.0, 10.0), (35.0, 10.0, 10.0, 20.0), (55.0, 10.0, 20.0, 30.0))
SEED000_ALT = ((0.0, 5.0, 4.0, 4.0), (40.0, 10.0, 4.0, 8.0))
SEED000_YAW = ((20.0, 5.0, 0.0, 1.0),)
SEED000_DURATION_S = 80.0


def seed000(tau: float):
    """(pos_ned_m, vel_ned_m_s, yaw_rad) at tau seconds; altitude starts at the 4 m hover."""
    x, vx = _staircase(tau, SEED000_X)
    y, vy = _staircase(tau, SEED000_Y)
    alt, valt = _staircase(tau, SEED000_ALT)
    yaw, _ = _staircase(tau, SEED000_YAW)
    return (x, y, -alt), (vx, vy, -valt), yaw


def circle(tau: float, radius_m: float = 5.0, period_s: float = 20.0, alt_m: float = 5.0):
    w = 2 * math.pi / period_s
    return ((radius_m * math.cos(w * tau) - radius_m, radius_m * math.sin(w * tau), -alt_m),
            (-radius_m * w * math.sin(w * tau), radius_m * w * math.cos(w * tau), 0.0), 0.0)


TRAJECTORIES = {"seed000": (seed000, SEED000_DURATION_S), "circle": (circle, math.inf)}
