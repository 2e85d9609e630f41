"""Step-response metrics and error integrals (numpy only; no simulation here).

Definitions (MATLAB `stepinfo`'s, so the numbers compare with the seeds' tables):

* ``y0``: the value at the step (mean of the samples before it when given, else the first sample);
  ``y_final``: the mean over the last ``final_window_s`` of the record (default: the last 10 %).
* rise time: from the first crossing of ``y0 + 10 %`` to the first crossing of ``y0 + 90 %`` of
  ``y_final - y0`` (crossings interpolated linearly between samples).
* peak overshoot: ``max(0, (peak - y_final) / (y_final - y0))`` in percent, signed with the step.
* settling time: from the step to the last time ``|y - y_final|`` leaves the band of ``band``
  (2 %) of ``|y_final - y0|`` (interpolated); 0 if the response never leaves it; NaN if it is
  still outside at the end of the record (not settled).
* steady-state error: ``reference - y_final`` (units of y) and in percent of the step size
  ``|reference - reference_before|``.
* ITAE = integral of t |e| dt, ISE = integral of e^2 dt from the step, with e the error in units of the
  step (``(reference - y) / step``), so they compare across axes and step sizes.
"""

from __future__ import annotations

import math

import numpy as np


def _crossing(t: np.ndarray, y: np.ndarray, level: float, sign: float) -> float:
    """First time sign*(y - level) >= 0, linearly interpolated; NaN if never."""
    s = sign * (y - level)
    idx = np.nonzero(s >= 0.0)[0]
    if not len(idx):
        return math.nan
    k = int(idx[0])
    if k == 0:
        return float(t[0])
    s0, s1 = s[k - 1], s[k]
    return float(t[k - 1] + (t[k] - t[k - 1]) * (-s0) / (s1 - s0))


def settling_time(t: np.ndarray, y: np.ndarray, y_final: float, tol: float, t_step: float = 0.0) -> float:
    """Time from t_step to the last exit from |y - y_final| <= tol (interpolated); NaN if outside at the end."""
    out = np.abs(y - y_final) > tol
    if not out.any():
        return 0.0
    k = int(np.nonzero(out)[0][-1])
    if k == len(y) - 1:
        return math.nan
    d0, d1 = abs(y[k] - y_final) - tol, abs(y[k + 1] - y_final) - tol
    tc = t[k] + (t[k + 1] - t[k]) * d0 / (d0 - d1) if d0 != d1 else t[k + 1]
    return max(0.0, float(tc - t_step))


def step_metrics(t, y, t_step: float = 0.0, reference: float | None = None, reference_before: float | None = None,
                 y0: float | None = None, final_window_s: float | None = None, band: float = 0.02) -> dict:
    """Metrics of one step response (t, y arrays; samples from t_step on are the response).

    reference: the setpoint after the step (default y_final: no steady-state error reported);
    reference_before: before it (default y0)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    pre = t < t_step
    post = ~pre
    tp, yp = t[post], y[post]
    if len(tp) < 3:
        raise ValueError("step_metrics: fewer than 3 samples after the step")
    if y0 is None:
        y0 = float(np.mean(y[pre])) if pre.any() else float(yp[0])
    if final_window_s is None:
        final_window_s = 0.1 * (tp[-1] - t_step)
    y_final = float(np.mean(yp[tp >= tp[-1] - final_window_s]))
    span = y_final - y0
    ref = y_final if reference is None else float(reference)
    ref0 = y0 if reference_before is None else float(reference_before)
    step = ref - ref0
    out = {"y0": y0, "y_final": y_final, "reference": ref, "step": step}
    if abs(span) < 1e-12:
        out.update(rise_time_s=math.nan, overshoot_pct=math.nan, settling_time_s=math.nan, peak=float(yp[0]),
                   peak_time_s=0.0)
    else:
        sgn = 1.0 if span > 0 else -1.0
        t10 = _crossing(tp, yp, y0 + 0.1 * span, sgn)
        t90 = _crossing(tp, yp, y0 + 0.9 * span, sgn)
        k = int(np.argmax(sgn * yp))
        out["rise_time_s"] = t90 - t10
        out["overshoot_pct"] = max(0.0, float(sgn * (yp[k] - y_final) / abs(span) * 100.0))
        out["peak"] = float(yp[k])
        out["peak_time_s"] = float(tp[k] - t_step)
        out["settling_time_s"] = settling_time(tp, yp, y_final, band * abs(span), t_step)
    out["steady_state_error"] = ref - y_final
    out["steady_state_error_pct"] = (ref - y_final) / abs(step) * 100.0 if abs(step) > 1e-12 else math.nan
    out.update(error_integrals(tp - t_step, yp, ref, step))
    return out


def error_integrals(t_rel, y, reference: float, step: float) -> dict:
    """ITAE and ISE of the normalised error (reference - y) / |step| over t_rel >= 0 (trapezoidal)."""
    t_rel = np.asarray(t_rel, dtype=float)
    scale = abs(step) if abs(step) > 1e-12 else 1.0
    e = (reference - np.asarray(y, dtype=float)) / scale
    return {"itae": float(np.trapezoid(t_rel * np.abs(e), t_rel)), "ise": float(np.trapezoid(e * e, t_rel))}


def control_effort(t, u, t_step: float) -> dict:
    """Motor-command effort after the step: u (N x motors, 0..1) against its mean before the step.

    effort_rms: RMS over motors and time of u - u_before; du_peak: max |u - u_before|;
    sat_pct: share of post-step samples with a motor at 0.0 / 1.0 (within 1e-3) or at the pre-step idle floor."""
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    pre, post = t < t_step, t >= t_step
    base = u[pre].mean(axis=0) if pre.any() else u[post][0]
    du = u[post] - base
    sat = np.any((u[post] >= 1.0 - 1e-3) | (u[post] <= 1e-3), axis=1)
    return {"effort_rms": float(np.sqrt(np.mean(du * du))), "du_peak": float(np.max(np.abs(du))),
            "sat_pct": float(100.0 * np.mean(sat))}


# -- closed forms (for the tests and the report's sanity lines) -----------------------------------------
def second_order_step(t, zeta: float, wn: float) -> np.ndarray:
    """Unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2), 0 < zeta < 1."""
    t = np.asarray(t, dtype=float)
    wd = wn * math.sqrt(1.0 - zeta * zeta)
    phi = math.acos(zeta)
    return 1.0 - np.exp(-zeta * wn * t) / math.sqrt(1.0 - zeta * zeta) * np.sin(wd * t + phi)


def second_order_overshoot_pct(zeta: float) -> float:
    return 100.0 * math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))
