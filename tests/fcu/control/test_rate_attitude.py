import math
import random

import pytest

from fcuemu.fcu.control.attitude import (AttitudeController, AttitudeGains, BacksteppingController,
                                  BacksteppingGains, EulerPidController, EulerPidGains, euler_rates,
                                  euler_to_quat, quat_to_euler, wrap_pi)
from fcuemu.fcu.control.rate import RateController, RateGains
from fcuemu.fcu.params import ParamRegistry

DT = 0.004
LEVEL = (1.0, 0.0, 0.0, 0.0)


def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


# ------------------------------------------------------------------------------ rate PID
def test_rate_gains_from_params_apply_k_to_pid_not_ff():
    p = ParamRegistry()
    p.set("MC_ROLLRATE_K", 2.0)
    p.set("MC_ROLLRATE_FF", 0.1)
    g = RateGains.from_params(p)
    assert g.p[0] == pytest.approx(2 * p["MC_ROLLRATE_P"])
    assert g.i[0] == pytest.approx(2 * p["MC_ROLLRATE_I"])
    assert g.d[0] == pytest.approx(2 * p["MC_ROLLRATE_D"])
    assert g.ff[0] == pytest.approx(0.1)
    assert g.int_lim == pytest.approx((0.3, 0.3, 0.3))
    assert g.d_cutoff_hz == 30.0


def test_rate_controller_px4_form():
    g = RateGains((0.15, 0.15, 0.2), (0.2, 0.2, 0.1), (0.003, 0.003, 0.0), (0.1, 0.0, 0.0))
    rc = RateController(g)
    t = rc.update((1.0, 0.0, -0.5), (0.0, 0.0, 0.0), DT)
    assert t == pytest.approx((0.15 + 0.1, 0.0, -0.1))
    e = math.radians(400)
    assert rc.integral[0] == pytest.approx(0.2 * (1 - (1 / e) ** 2) * DT)
    # derivative on the measured rate: a rate increase gives a negative D contribution
    t2 = rc.update((1.0, 0.0, -0.5), (0.1, 0.0, 0.0), DT)
    assert t2[0] < 0.15 * 0.9 + 0.1 + rc.integral[0]


def test_rate_anti_windup_landed_and_reset():
    rc = RateController(RateGains.from_params(ParamRegistry()))
    rc.set_saturation((True, False, False), (False, True, False))
    for _ in range(100):
        rc.update((1.0, -1.0, 1.0), (0.0, 0.0, 0.0), DT)
    i = rc.integral
    assert i[0] == 0.0 and i[1] == 0.0 and i[2] > 0.0
    rc.reset()
    for _ in range(100):
        rc.update((1.0, 1.0, 1.0), (0.0, 0.0, 0.0), DT, landed=True)
    assert rc.integral == (0.0, 0.0, 0.0)
    rc.set_saturation((False,) * 3, (False,) * 3)
    for _ in range(2000):
        rc.update((3.0, 3.0, 3.0), (0.0, 0.0, 0.0), DT)
    assert rc.integral == pytest.approx((0.3, 0.3, 0.3))


# ------------------------------------------------------------------------------ PX4 attitude P
def test_attitude_zero_error_and_small_errors():
    ac = AttitudeController(AttitudeGains((6.5, 6.5, 2.8), 0.4, (10.0, 10.0, 10.0)))
    assert ac.update(LEVEL, LEVEL) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    e = 0.05
    assert ac.update(LEVEL, euler_to_quat(e, 0, 0)) == pytest.approx((6.5 * 2 * math.sin(e / 2), 0, 0), abs=1e-9)
    assert ac.update(LEVEL, euler_to_quat(0, -e, 0)) == pytest.approx((0, -6.5 * 2 * math.sin(e / 2), 0), abs=1e-9)
    # pure yaw error: the yaw weight is compensated, net gain MC_YAW_P
    r = ac.update(LEVEL, euler_to_quat(0, 0, e))
    assert r == pytest.approx((0, 0, 2.8 / 0.4 * 2 * math.sin(0.4 * e / 2)), rel=1e-9, abs=1e-12)
    assert r[2] == pytest.approx(2.8 * e, rel=1e-3)


def test_attitude_rate_limits_and_yawspeed_feedforward():
    lim = (math.radians(220), math.radians(220), math.radians(200))
    ac = AttitudeController(AttitudeGains((6.5, 6.5, 2.8), 0.4, lim))
    r = ac.update(LEVEL, euler_to_quat(1.2, 0, 0))
    assert r[0] == pytest.approx(lim[0])
    r = ac.update(LEVEL, LEVEL, yawspeed_ff=0.5)
    assert r == pytest.approx((0, 0, 0.5))
    # rolled 90 deg: world z-rate appears on body y
    q = euler_to_quat(math.pi / 2, 0, 0)
    r = ac.update(q, q, yawspeed_ff=0.5)
    assert r == pytest.approx((0, 0.5, 0), abs=1e-9)


def test_attitude_prioritizes_tilt_over_yaw():
    ac = AttitudeController(AttitudeGains((6.5, 6.5, 2.8), 0.4, (100.0,) * 3))
    roll_only = ac.update(LEVEL, euler_to_quat(0.3, 0, 0))
    both = ac.update(LEVEL, euler_to_quat(0.3, 0, 1.0))
    # the tilt correction (x, y) is as large as without the yaw error: tilt first
    assert math.hypot(both[0], both[1]) >= 0.9 * abs(roll_only[0])
    full = AttitudeController(AttitudeGains((6.5, 6.5, 2.8), 1.0, (100.0,) * 3)).update(LEVEL, euler_to_quat(0.3, 0, 1.0))
    assert abs(both[2]) < abs(full[2]) * 1.2


def test_attitude_corner_cases_are_finite():
    ac = AttitudeController()
    random.seed(5)
    for qd in [(0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0), (-1.0, 0.0, 0.0, 0.0)]:
        assert all(math.isfinite(v) for v in ac.update(LEVEL, qd))
    for _ in range(500):
        a = euler_to_quat(random.uniform(-3, 3), random.uniform(-1.5, 1.5), random.uniform(-3, 3))
        b = euler_to_quat(random.uniform(-3, 3), random.uniform(-1.5, 1.5), random.uniform(-3, 3))
        assert all(math.isfinite(v) for v in ac.update(a, b))


def test_attitude_error_points_toward_setpoint():
    """Applying the rate setpoint for a short time reduces the attitude error (any attitude)."""
    ac = AttitudeController(AttitudeGains((6.5, 6.5, 2.8), 0.4, (100.0,) * 3))
    random.seed(9)

    def angle(a, b):
        w = abs(sum(x * y for x, y in zip(a, b)))
        return 2 * math.acos(min(1.0, w))

    for _ in range(200):
        q = euler_to_quat(random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-3, 3))
        qd = euler_to_quat(random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-3, 3))
        w = ac.update(q, qd)
        h = 1e-3
        q2 = qmul(q, (1.0, 0.5 * w[0] * h, 0.5 * w[1] * h, 0.5 * w[2] * h))
        n = math.sqrt(sum(v * v for v in q2))
        q2 = tuple(v / n for v in q2)
        assert angle(q2, qd) < angle(q, qd) + 1e-12


def test_euler_helpers():
    for r, p, y in [(0.1, -0.2, 0.3), (-1.0, 0.7, -2.5), (0.0, 0.0, math.pi - 1e-3)]:
        assert quat_to_euler(euler_to_quat(r, p, y)) == pytest.approx((r, p, y))
    assert wrap_pi(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert euler_rates(0.0, 0.0, (0.1, 0.2, 0.3)) == pytest.approx((0.1, 0.2, 0.3))


# ------------------------------------------------------------------------------ Euler PID (mode 1)
def test_euler_pid_torque_is_inertia_times_gains():
    I = (7.2e-3, 7.2e-3, 1.1e-2)
    g = EulerPidGains((100.0, 120.0, 30.0), (0.0, 0.0, 0.0), (10.0, 12.0, 8.0), 30.0, I)
    c = EulerPidController(g)
    t = c.update(euler_to_quat(0.1, -0.05, 0.2), (0.0, 0.0, 0.0), (0.5, 0.0, 0.0), DT)
    assert t[0] == pytest.approx(I[0] * (100 * 0.1 - 10 * 0.5))
    assert t[1] == pytest.approx(I[1] * (120 * -0.05))
    assert t[2] == pytest.approx(I[2] * 30 * 0.2)
    # yaw error wraps through +-pi
    t = c.update(euler_to_quat(0, 0, 3.0), (0.0, 0.0, -3.0), (0.0, 0.0, 0.0), DT)
    assert t[2] == pytest.approx(I[2] * 30 * wrap_pi(6.0))


def test_euler_pid_integrates_with_anti_windup():
    c = EulerPidController(EulerPidGains.from_params(ParamRegistry()))
    c.set_saturation((True, False, False), (False, False, False))
    for _ in range(50):
        c.update(euler_to_quat(0.1, 0.1, 0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), DT)
    assert c.pids[0].integral == 0.0 and c.pids[1].integral > 0.0


# ------------------------------------------------------------------------------ backstepping (mode 2)
def bs_model_derivative(x, U, g: BacksteppingGains, omega_r):
    """Seed 000 / Bouabdallah axis model in FRD with U in N m (see attitude.py)."""
    (ix, iy, iz), jr = g.inertia, g.jr
    phi, p, theta, q, psi, r = x
    return (p, (iy - iz) / ix * q * r + jr / ix * q * omega_r + U[0] / ix,
            q, (iz - ix) / iy * p * r - jr / iy * p * omega_r + U[1] / iy,
            r, (ix - iy) / iz * p * q + U[2] / iz)


def test_backstepping_lyapunov_derivative_is_negative_definite():
    """With e1 = phid - phi, e2 = phidot - phid_dot - c1 e1: V' = -c1 e1^2 - c2 e2^2 (each axis)."""
    g = BacksteppingGains((27.79, 285.74, 4.70, 45.02, 4.55, 21.67), (7.2e-3, 7.2e-3, 1.1e-2), 6.3e-5)
    c = BacksteppingController(g)
    random.seed(2)
    cs = g.c
    for _ in range(200):
        x = [random.uniform(-0.5, 0.5) if i % 2 == 0 else random.uniform(-2, 2) for i in range(6)]
        d = (random.uniform(-0.5, 0.5), random.uniform(-0.5, 0.5), random.uniform(-0.5, 0.5))
        om = random.uniform(-300, 300)
        U = c.update(euler_to_quat(*d), (x[0], x[2], x[4]), (x[1], x[3], x[5]), om)
        xd = bs_model_derivative(x, U, g, om)
        for ax in range(3):
            c1, c2 = cs[2 * ax], cs[2 * ax + 1]
            e1 = d[ax] - x[2 * ax]
            e2 = x[2 * ax + 1] - c1 * e1
            e1d = -xd[2 * ax]                     # desired angle constant
            e2d = xd[2 * ax + 1] - c1 * e1d
            vdot = e1 * e1d + e2 * e2d
            assert vdot == pytest.approx(-c1 * e1 * e1 - c2 * e2 * e2, rel=1e-9, abs=1e-9)


def test_backstepping_is_a_pd_at_hover():
    g = BacksteppingGains((8.0, 20.0, 8.0, 20.0, 4.0, 14.0), (5e-3, 5e-3, 1e-2), 0.0)
    c = BacksteppingController(g)
    e, w = 0.05, 0.3
    t = c.update(euler_to_quat(e, 0, 0), (0.0, 0.0, 0.0), (w, 0.0, 0.0))
    assert t[0] == pytest.approx(5e-3 * ((1 + 8 * 20) * e - (8 + 20) * w))


def test_backstepping_gyroscopic_sign_matches_the_plant():
    """sim.dynamics: p_dot gets +q Jr sum(spin w)/Ixx; our a2 q Omega_r with Omega_r = sum(spin w)."""
    from fcuemu.sim.airframe import load_airframe
    from fcuemu.sim.dynamics import Model, rest_state
    af = load_airframe("seed000")
    m = Model(af)
    x = rest_state()
    w = (700.0, 690.0, 650.0, 640.0)
    q_rate = 0.7
    base = m.rates(*x[3:10], 0.0, q_rate, 0.0, *w, 0.0, 0.0, 0.0)
    m2 = Model(af)
    m2.gyroscopic = False
    from fcuemu.sim import dynamics
    m2.rates = dynamics._make_rates(m2)
    nogyro = m2.rates(*x[3:10], 0.0, q_rate, 0.0, *w, 0.0, 0.0, 0.0)
    omega_r = sum(r.spin * wi for r, wi in zip(af.rotors, w))
    ix = af.inertia_kg_m2[0]
    assert base[7] - nogyro[7] == pytest.approx(af.rotor_inertia_kg_m2 / ix * q_rate * omega_r)
