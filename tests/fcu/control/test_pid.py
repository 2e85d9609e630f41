import math

import pytest

from fcuemu.fcu.control.pid import Pid, PidGains, lowpass_alpha

DT = 0.004


def test_p_i_d_terms_and_order():
    p = Pid(PidGains(kp=2.0, ki=10.0, kd=0.0))
    # output uses the integral of the previous steps, then integrates (PX4 order)
    assert p.update(1.0, 0.0, DT) == pytest.approx(2.0)
    assert p.integral == pytest.approx(10.0 * 1.0 * DT)
    assert p.update(1.0, 0.0, DT) == pytest.approx(2.0 + 0.04)


def test_derivative_on_measurement_no_setpoint_kick():
    p = Pid(PidGains(kp=0.0, kd=1.0))
    p.update(0.0, 0.0, DT)
    assert p.update(10.0, 0.0, DT) == 0.0          # setpoint step: no kick
    out = p.update(10.0, 0.1, DT)                  # measurement moves: -kd * d(meas)/dt
    assert out == pytest.approx(-0.1 / DT)


def test_derivative_lowpass_first_order():
    g = PidGains(kp=0.0, kd=1.0, d_cutoff_hz=30.0)
    p = Pid(g)
    p.update(0.0, 0.0, DT)
    a = lowpass_alpha(30.0, DT)
    assert a == pytest.approx(DT / (DT + 1 / (2 * math.pi * 30.0)))
    out = p.update(0.0, 1.0, DT)                   # a unit ramp step of the measurement
    assert out == pytest.approx(-a * (1.0 / DT))
    # converges to the true derivative for a constant ramp
    for k in range(2, 200):
        out = p.update(0.0, float(k), DT)
    assert out == pytest.approx(-1.0 / DT, rel=1e-6)


def test_measured_rate_and_setpoint_rate():
    p = Pid(PidGains(kp=0.0, kd=2.0))
    assert p.update(0.0, 0.0, DT, meas_rate=0.5, sp_rate=1.5) == pytest.approx(2.0)


def test_integrator_limit_and_output_limit():
    p = Pid(PidGains(kp=0.0, ki=100.0, int_lim=0.3))
    for _ in range(100):
        p.update(1.0, 0.0, DT)
    assert p.integral == pytest.approx(0.3)
    q = Pid(PidGains(kp=10.0, ki=1.0, out_lim=1.0))
    assert q.update(1.0, 0.0, DT) == 1.0
    assert q.integral == 0.0                       # own output saturation stops integration


def test_anti_windup_stops_only_the_saturated_direction():
    p = Pid(PidGains(kp=0.0, ki=1.0))
    p.update(1.0, 0.0, DT, sat_pos=True)
    assert p.integral == 0.0
    p.update(-1.0, 0.0, DT, sat_pos=True)          # unwinding is allowed
    assert p.integral == pytest.approx(-DT)
    p.update(-1.0, 0.0, DT, sat_neg=True)
    assert p.integral == pytest.approx(-DT)
    p.update(1.0, 0.0, DT, sat_neg=True)
    assert p.integral == pytest.approx(0.0)


def test_i_factor_fades_integration_for_large_errors():
    p = Pid(PidGains(kp=0.0, ki=1.0, i_err_scale=2.0))
    p.update(1.0, 0.0, DT)
    assert p.integral == pytest.approx(0.75 * DT)
    q = Pid(PidGains(kp=0.0, ki=1.0, i_err_scale=2.0))
    q.update(3.0, 0.0, DT)
    assert q.integral == 0.0


def test_hold_integral_reset_and_snapshot():
    p = Pid(PidGains(kp=1.0, ki=1.0, kd=0.1, d_cutoff_hz=20.0))
    p.update(1.0, 0.0, DT, integrate=False)
    assert p.integral == 0.0
    for k in range(10):
        p.update(1.0, 0.01 * k, DT)
    snap = p.snapshot()
    a = [p.update(1.0, 0.2, DT) for _ in range(3)]
    p.restore(snap)
    assert [p.update(1.0, 0.2, DT) for _ in range(3)] == a   # deterministic, state is explicit
    p.reset()
    assert p.integral == 0.0 and not p.have_prev and p.d_filt == 0.0


def test_set_gains_keeps_state_and_clamps_integral():
    p = Pid(PidGains(kp=1.0, ki=100.0, int_lim=1.0))
    for _ in range(10):
        p.update(1.0, 0.0, DT)
    assert p.integral == pytest.approx(1.0)
    p.set_gains(PidGains(kp=1.0, ki=100.0, int_lim=0.5))
    assert p.integral == 0.5


def test_nan_sample_does_not_poison_integral():
    p = Pid(PidGains(kp=1.0, ki=1.0))
    p.update(1.0, 0.0, DT)
    i = p.integral
    p.update(math.nan, 0.0, DT)
    assert p.integral == i
