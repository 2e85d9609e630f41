"""Step metrics against closed-form first- and second-order responses (within 1 %)."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from fcuemu.tools.analyze.metrics import (control_effort, error_integrals, second_order_overshoot_pct, second_order_step,
                                   settling_time, step_metrics)


def _sampled(fun, t_end, dt=1e-3, t_pre=0.5):
    t = np.arange(-t_pre, t_end + dt / 2, dt)
    return t, np.where(t < 0.0, 0.0, fun(np.maximum(t, 0.0)))


@pytest.mark.parametrize("zeta, wn", [(0.2, 2.0), (0.4, 3.0), (0.6, 10.0), (0.8, 1.0)])
def test_second_order_closed_form(zeta, wn):
    t_end = 12.0 / (zeta * wn)
    t, y = _sampled(lambda tt: second_order_step(tt, zeta, wn), t_end, dt=min(1e-3, 0.01 / wn))
    m = step_metrics(t, y, 0.0, reference=1.0, reference_before=0.0)
    f = lambda tt: float(second_order_step(tt, zeta, wn)) # noqa: E731
    wd = wn * math.sqrt(1 - zeta * zeta)
    t10 = brentq(lambda tt: f(tt) - 0.1, 0.0, math.pi / wd)
    t90 = brentq(lambda tt: f(tt) - 0.9, 0.0, math.pi / wd)
    # exact 2 % settling: the last exit from the band (closed form on a fine grid, then a root)
    tt = np.arange(0.0, t_end, 1e-4)
    k = np.nonzero(np.abs(second_order_step(tt, zeta, wn) - 1.0) > 0.02)[0][-1]
    ts = brentq(lambda x: abs(f(x) - 1.0) - 0.02, tt[k], tt[k + 1])
    assert m["overshoot_pct"] == pytest.approx(second_order_overshoot_pct(zeta), rel=0.01)
    assert m["peak_time_s"] == pytest.approx(math.pi / wd, rel=0.01)
    assert m["rise_time_s"] == pytest.approx(t90 - t10, rel=0.01)
    assert m["settling_time_s"] == pytest.approx(ts, rel=0.01)
    assert abs(m["steady_state_error"]) < 1e-3


def test_first_order_closed_form():
    tau = 0.35
    t, y = _sampled(lambda tt: 1.0 - np.exp(-tt / tau), 20 * tau, dt=1e-3)
    m = step_metrics(t, 2.0 * y, 0.0, reference=2.0, reference_before=0.0)
    assert m["rise_time_s"] == pytest.approx(tau * math.log(9.0), rel=0.01)
    assert m["settling_time_s"] == pytest.approx(tau * math.log(50.0), rel=0.01)
    assert m["overshoot_pct"] == pytest.approx(0.0, abs=1e-6)
    # ITAE / ISE of e = exp(-t / tau) (normalised by the step): tau^2 and tau / 2
    assert m["itae"] == pytest.approx(tau * tau, rel=0.01)
    assert m["ise"] == pytest.approx(tau / 2.0, rel=0.01)


def test_steady_state_error_and_negative_steps():
    tau = 0.2
    t, y = _sampled(lambda tt: 1.0 - np.exp(-tt / tau), 5.0)
    m = step_metrics(t, -0.8 * y + 3.0, 0.0, reference=2.0, reference_before=3.0)  # a step down that stops short
    assert m["y_final"] == pytest.approx(2.2, abs=1e-4)
    assert m["steady_state_error"] == pytest.approx(-0.2, abs=1e-4)
    assert m["steady_state_error_pct"] == pytest.approx(-20.0, abs=0.01)
    assert m["rise_time_s"] == pytest.approx(tau * math.log(9.0), rel=0.01)


def test_not_settled_is_nan_and_effort():
    t = np.linspace(0.0, 1.0, 101)
    assert math.isnan(settling_time(t, np.sin(20 * t), 0.0, 0.02))
    u = np.full((101, 4), 0.5)
    u[t >= 0.5, 0] = 0.7
    e = control_effort(t, u, 0.5)
    assert e["du_peak"] == pytest.approx(0.2)
    assert e["effort_rms"] == pytest.approx(0.1)
    assert error_integrals([0.0, 1.0], [0.0, 0.0], 1.0, 1.0)["ise"] == pytest.approx(1.0)
