"""Seed 001's angle PD/PID (ATT_CTRL_MODE 3): its gains, its law, its closed loop, its thrust rule."""

import math

import numpy as np
import pytest

from fcuemu.fcu.control.angle_pid import (AnglePidController, AnglePidGains, closed_loop_poly, tilt_thrust)
from fcuemu.fcu.control.attitude import euler_to_quat
from fcuemu.fcu.control.chain import MODE_ANGLE_PID, ControlChain
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.topics import AttitudeSetpoint, Estimate

LEVEL = (1.0, 0.0, 0.0, 0.0)
I = (5e-3, 5e-3, 10e-3)  # seed 001 simulate.m


def test_defaults_are_controller_m():
    p = ParamRegistry()
    g = AnglePidGains.from_params(p)
    assert (g.kd, g.kp, g.ki) == (4.0, 3.0, 5.5)
    p.set("ATT_CTRL_MODE", 3)
    p.set("ANG_KI", -5.5)  # the printed sign is representable
    assert p["ANG_KI"] == -5.5


def test_law_is_inertia_times_pd_on_the_euler_angles():
    c = AnglePidController(AnglePidGains(kp=3.0, ki=0.0, kd=4.0, inertia=I))
    roll, pitch = 0.1, -0.05
    tau = c.update(LEVEL, (roll, pitch, 0.2), (0.5, 0.0, 0.0), 0.004)
    assert tau[0] == pytest.approx(I[0] * (3.0 * -roll - 4.0 * 0.5))
    # pitch: e = +0.05, and the roll rate seen in pitch' is zero at zero yaw rate
    assert tau[1] == pytest.approx(I[1] * (3.0 * 0.05), rel=1e-9)
    assert tau[2] == pytest.approx(I[2] * (3.0 * -0.2))  # a pure roll rate moves no other Euler angle here


def _fly_axis(ki: float, seconds: float = 20.0, disturbance: float = 0.0, rate0: float = math.radians(300)):
    """The core on one rigid axis (roll of seed 001's vehicle, its own Euler integration at 4 ms),
    without the integrator limit (controller.m has none)."""
    c = AnglePidController(AnglePidGains(kp=3.0, ki=ki, kd=4.0, int_lim=math.inf, inertia=I))
    dt = 0.004
    angle, rate = 0.0, rate0
    out = []
    for _ in range(int(seconds / dt)):
        tau = c.update(LEVEL, (angle, 0.0, 0.0), (rate, 0.0, 0.0), dt)[0]
        rate += dt * (tau + disturbance) / I[0]
        angle += dt * rate
        out.append(angle)
        if abs(angle) > 100:
            break
    return np.array(out)


def test_pd_leaves_a_steady_state_error_and_pid_removes_it():
    d = 3.0 * I[0] * math.radians(2.0)  # a torque the PD holds at 2 degrees
    pd = _fly_axis(0.0, disturbance=d)
    pid = _fly_axis(5.5, seconds=45.0, disturbance=d)  # its slowest roots: -0.20 +- 1.22j
    assert math.degrees(pd[-1]) == pytest.approx(2.0, abs=0.01)       # e_ss = d / (I Kp)
    assert abs(math.degrees(pid[-1])) < 0.02


def test_printed_sign_is_unstable_with_a_root_at_plus_0_80():
    roots = np.roots(closed_loop_poly(3.0, -5.5, 4.0))
    real = sorted(r.real for r in roots if abs(r.imag) < 1e-9)
    assert real[-1] == pytest.approx(0.80, abs=0.005)
    assert all(r.real < 0 for r in np.roots(closed_loop_poly(3.0, 5.5, 4.0)))
    assert all(r.real < 0 for r in np.roots(closed_loop_poly(3.0, 0.0, 4.0)[:3]))
    # ... and the core flown with it diverges at that rate: e^(0.80 t)
    a = _fly_axis(-5.5, seconds=12.0)
    growth = math.log(abs(a[-1]) / abs(a[len(a) // 2])) / (len(a) // 2 * 0.004)
    assert growth == pytest.approx(0.80, abs=0.03)
    assert abs(_fly_axis(5.5, seconds=45.0)[-1]) < 1e-3


def test_integral_held_while_landed_and_in_a_saturated_direction():
    c = AnglePidController(AnglePidGains(inertia=I))
    c.update(LEVEL, (0.1, 0.0, 0.0), (0.0, 0.0, 0.0), 0.004, landed=True)
    assert c.pids[0].integral == 0.0
    c.sat_neg = (True, False, False)  # more negative roll torque impossible: e < 0 does not integrate
    c.update(LEVEL, (0.1, 0.0, 0.0), (0.0, 0.0, 0.0), 0.004)
    assert c.pids[0].integral == 0.0
    c.sat_neg = (False, False, False)
    c.update(LEVEL, (0.1, 0.0, 0.0), (0.0, 0.0, 0.0), 0.004)
    assert c.pids[0].integral == pytest.approx(5.5 * -0.1 * 0.004)


def test_tilt_thrust_is_controller_m_total_within_limits():
    assert tilt_thrust(0.5, 0.0, 0.0) == 0.5
    assert tilt_thrust(0.5, math.radians(30), math.radians(20)) == pytest.approx(
        0.5 / (math.cos(math.radians(30)) * math.cos(math.radians(20))))
    assert tilt_thrust(0.5, math.radians(80), 0.0) == pytest.approx(1.0)  # floored divisor, clipped
    assert tilt_thrust(0.3, math.radians(70), 0.0) == pytest.approx(0.6)


def test_chain_mode_3_and_its_thrust_only_without_the_position_loop():
    p = ParamRegistry()
    p.set("ATT_CTRL_MODE", 3)
    ch = ControlChain(p)
    assert ch.mode == MODE_ANGLE_PID
    est = Estimate(q_wxyz=euler_to_quat(0.2, 0.0, 0.0), roll_rad=0.2, attitude_valid=True)
    sp = AttitudeSetpoint(0, LEVEL, (0.0, 0.0, -0.5))
    t = ch.attitude(sp, est, 0.004)
    assert t[0] < 0.0 and t[1] == 0.0
    assert ch.collective(sp, est, position_controlled=False) == pytest.approx(0.5 / math.cos(0.2))
    assert ch.collective(sp, est, position_controlled=True) == 0.5
    p.set("ATT_CTRL_MODE", 1)
    assert ch.collective(sp, est, position_controlled=False) == 0.5  # other laws: the setpoint's thrust
