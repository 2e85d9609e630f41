"""Seed 001's own simulation (simulate.m + controller.m as printed), ported line by line to numpy:
what the seed's numbers do in the seed's own code, as a reference for ATT_CTRL_MODE 3.

Findings (README of tools/scenario/builtin): its PD ends with an angle offset of exactly
-dt * thetadot(0) (controller.m integrates the rates one step behind simulate.m: a measurement
offset, up to 1.5 deg for 300 deg/s); its printed PID (`- Ki integral2`) diverges within seconds;
with the sign corrected the PID ends at the PD's very angles - an integral of a biased angle
cannot remove the bias. The PD's "significant steady-state error" is that offset.
"""

import numpy as np
import pytest

G, M, L, K, B, KD_AIR, DT = 9.81, 0.5, 0.25, 3e-6, 1e-7, 0.25, 0.005
INERTIA = np.diag([5e-3, 5e-3, 10e-3])
INERTIA_INV = np.linalg.inv(INERTIA)


def _rotation(a):
    phi, th, psi = a
    c, s = np.cos, np.sin
    return np.array([[c(psi) * c(th), c(psi) * s(th) * s(phi) - s(psi) * c(phi), c(psi) * s(th) * c(phi) + s(psi) * s(phi)],
                     [s(psi) * c(th), s(psi) * s(th) * s(phi) + c(psi) * c(phi), s(psi) * s(th) * c(phi) - s(phi) * c(psi)],
                     [-s(th), c(th) * s(phi), c(th) * c(phi)]])


def _w(a):
    phi, th, _ = a
    return np.array([[1, 0, -np.sin(th)], [0, np.cos(phi), np.cos(th) * np.sin(phi)],
                     [0, -np.sin(phi), np.cos(th) * np.cos(phi)]])


def simulate(ki: float, seconds: float, thetadot0_deg):
    """simulate.m with controller.m's pd_controller (ki = 0) or pid_controller: `err = Kd thetadot +
    Kp integral + ki integral2` (the printed code is ki = -5.5). Returns the angles (deg) per step."""
    xdot, theta = np.zeros(3), np.zeros(3)
    thetadot = np.radians(np.asarray(thetadot0_deg, float))
    integral, integral2 = np.zeros(3), np.zeros(3)
    ix, iy, iz = np.diag(INERTIA)
    out = []
    for _ in range(int(round(seconds / DT))):
        total = M * G / K / (np.cos(integral[0]) * np.cos(integral[1]))
        e1, e2, e3 = 4.0 * thetadot + 3.0 * integral + ki * integral2
        inputs = np.array([total / 4 - (2 * B * e1 * ix + e3 * iz * K * L) / (4 * B * K * L),
                           total / 4 + e3 * iz / (4 * B) - (e2 * iy) / (2 * K * L),
                           total / 4 - (-2 * B * e1 * ix + e3 * iz * K * L) / (4 * B * K * L),
                           total / 4 + e3 * iz / (4 * B) + (e2 * iy) / (2 * K * L)])
        integral = integral + DT * thetadot
        integral2 = integral2 + DT * integral
        omega = _w(theta) @ thetadot
        tau = np.array([L * K * (inputs[0] - inputs[2]), L * K * (inputs[1] - inputs[3]),
                        B * (inputs[0] - inputs[1] + inputs[2] - inputs[3])])
        omega = omega + DT * INERTIA_INV @ (tau - np.cross(omega, INERTIA @ omega))
        thetadot = np.linalg.solve(_w(theta), omega)
        theta = theta + DT * thetadot
        xdot = xdot + DT * (np.array([0, 0, -G]) + _rotation(theta) @ np.array([0, 0, K * inputs.sum()]) / M
                            - KD_AIR * xdot)
        out.append(np.degrees(theta))
        if np.abs(theta).max() > 10.0:
            break
    return np.array(out)


KICK = (82.0, -138.0, -275.0)  # deg/s, one draw of `2 * 300 * rand - 300`


def test_seed_pd_offset_is_its_integration_lag():
    pd = simulate(0.0, 20.0, KICK)
    assert pd[-1] == pytest.approx(-DT * np.array(KICK), abs=0.01)   # e.g. 1.4 deg in yaw


def test_seed_printed_pid_diverges_and_the_corrected_one_keeps_the_offset():
    printed = simulate(-5.5, 8.0, KICK)
    assert len(printed) < 8.0 / DT and np.abs(printed[-1]).max() > 500   # gone in a few seconds
    fixed = simulate(+5.5, 40.0, KICK)  # its slowest roots -0.20 +- 1.22j: 40 s to settle
    assert fixed[-1] == pytest.approx(-DT * np.array(KICK), abs=0.02)
