"""Signals of a run and the checks a scenario asserts on them (the flight itself, not MIL vs PIL).

Signals, all aligned on the control step index:
  true state (sim): x y z vx vy vz p q r w1..w4 u1..u4 on_ground armed, and alt (= -z, height above
      the home plane), roll pitch yaw (rad, from the quaternion), speed_xy
  estimate (fcu): est_x est_y est_z est_vx est_vy est_vz est_alt est_roll est_pitch est_yaw
  setpoints (fcu): sp_x sp_y sp_z sp_vx sp_vy sp_vz sp_yaw thrust; any fcu column as fcu.<name>
  reference (the scenario's offboard setpoint / trajectory / attitude): ref_x ref_y ref_z ref_roll ref_pitch
      ref_yaw, ref_alt
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

REF_AXES = ("x", "y", "z", "roll", "pitch", "yaw")  # a run's reference: ref_x ... ref_yaw
ANGLES = {"roll", "pitch", "yaw", "est_roll", "est_pitch", "est_yaw", "sp_yaw", "ref_yaw", "ref_roll", "ref_pitch"}


def quat_to_euler(qw, qx, qy, qz):
    roll = np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1.0, 1.0))
    yaw = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return roll, pitch, yaw


def signals(run) -> dict:
    """Every named signal of a RunLog, as numpy arrays of one length."""
    sim, fcu, ref = run.sim, run.fcu, run.ref
    n = min(len(sim["t_us"]), len(fcu["t_us"]))
    out = {"t": (sim["t_us"][:n] - getattr(run, "t0_us", 0)) / 1e6}  # scenario time (from a snapshot's)
    for c, v in sim.items():
        if c != "t_us":
            out[c] = v[:n]
    out["alt"] = -out["z"]
    out["roll"], out["pitch"], out["yaw"] = quat_to_euler(out["qw"], out["qx"], out["qy"], out["qz"])
    out["speed_xy"] = np.hypot(out["vx"], out["vy"])
    for c in ("x", "y", "z", "vx", "vy", "vz"):
        out[f"est_{c}"] = fcu[c][:n]
    out["est_alt"] = -fcu["z"][:n]
    out["est_roll"], out["est_pitch"], out["est_yaw"] = quat_to_euler(fcu["qw"][:n], fcu["qx"][:n], fcu["qy"][:n],
                                                                      fcu["qz"][:n])
    for c in ("sp_x", "sp_y", "sp_z", "sp_vx", "sp_vy", "sp_vz", "sp_yaw", "thrust"):
        out[c] = fcu[c][:n]
    for c, v in fcu.items():
        out[f"fcu.{c}"] = v[:n]
    for c, v in ref.items():
        out[c] = v[:n]
    out["ref_alt"] = -out["ref_z"]
    return out


@dataclass
class AssertionResult:
    name: str
    passed: bool
    message: str
    values: dict


def _diff(a, b, angle: bool):
    d = a - b
    return (d + math.pi) % (2 * math.pi) - math.pi if angle else d


def evaluate(assertion, sig: dict) -> AssertionResult:
    a = assertion
    name = a.name or f"{a.signal} {', '.join(f'{k}={v:g}' for k, v in a.checks.items())}"
    if a.signal not in sig:
        return AssertionResult(name, False, f"unknown signal {a.signal!r}", {})
    t = sig["t"]
    s = sig[a.signal]
    window = (t >= a.after_s) & (t <= a.before_s)
    if not window.any():
        return AssertionResult(name, False, f"window {a.after_s}..{a.before_s} s has no samples", {})
    if a.ref is None:
        base = a.signal.removeprefix("est_")
        ref = sig.get(f"ref_{base}")
    elif isinstance(a.ref, str):
        ref = sig.get(a.ref)
        if ref is None:
            return AssertionResult(name, False, f"unknown reference signal {a.ref!r}", {})
    else:
        ref = np.full_like(s, float(a.ref))
    angle = a.signal in ANGLES
    values, failures = {}, []
    sw = s[window]

    def need_ref():
        if ref is None or np.isnan(ref[window]).all():
            failures.append("no reference for this signal")
            return None
        return _diff(sw, ref[window], angle)

    c = a.checks
    if "max_abs_error" in c and (e := need_ref()) is not None:
        values["max_abs_error"] = v = float(np.nanmax(np.abs(e)))
        if not v <= c["max_abs_error"]:
            failures.append(f"max |{a.signal} - ref| = {v:.4g} > {c['max_abs_error']:g}")
    if "rmse_max" in c and (e := need_ref()) is not None:
        values["rmse"] = v = float(np.sqrt(np.nanmean(e * e)))
        if not v <= c["rmse_max"]:
            failures.append(f"RMSE {v:.4g} > {c['rmse_max']:g}")
    if "final_abs_error" in c and (e := need_ref()) is not None:
        values["final_abs_error"] = v = float(abs(e[-1]))
        if not v <= c["final_abs_error"]:
            failures.append(f"final error {v:.4g} > {c['final_abs_error']:g}")
    if "max_deviation" in c:
        dev = _diff(sw, float(np.mean(sw)), angle)
        values["max_deviation"] = v = float(np.max(np.abs(dev)))
        if not v <= c["max_deviation"]:
            failures.append(f"{a.signal} strays {v:.4g} from its mean > {c['max_deviation']:g}")
    if "min" in c:
        values["min"] = v = float(np.min(sw))
        if not v >= c["min"]:
            failures.append(f"min {a.signal} = {v:.4g} < {c['min']:g}")
    if "max" in c:
        values["max"] = v = float(np.max(sw))
        if not v <= c["max"]:
            failures.append(f"max {a.signal} = {v:.4g} > {c['max']:g}")
    if "overshoot_pct_max" in c or "settle_s_max" in c:
        pre = s[(t >= a.step_t - 1.0) & (t < a.step_t)]
        post_t = t[window & (t >= a.step_t)]
        post = s[window & (t >= a.step_t)]
        if len(pre) == 0 or len(post) < 2:
            failures.append("step window empty")
        else:
            v0 = float(np.mean(pre))
            v1 = float(np.mean(post[post_t >= post_t[-1] - 1.0]))
            size = v1 - v0
            if abs(size) < 1e-6:
                failures.append("no step in the signal")
            else:
                over = float(np.max((post - v1) * math.copysign(1.0, size)) / abs(size) * 100.0)
                values["overshoot_pct"] = max(0.0, over)
                outside = np.nonzero(np.abs(post - v1) > a.settle_band_pct / 100.0 * abs(size))[0]
                settle = float(post_t[outside[-1]] - a.step_t) if len(outside) else 0.0
                values["settle_s"] = settle
                if "overshoot_pct_max" in c and not values["overshoot_pct"] <= c["overshoot_pct_max"]:
                    failures.append(f"overshoot {values['overshoot_pct']:.1f}% > {c['overshoot_pct_max']:g}%")
                if "settle_s_max" in c and not settle <= c["settle_s_max"]:
                    failures.append(f"settling {settle:.2f} s > {c['settle_s_max']:g} s")
    return AssertionResult(name, not failures, "; ".join(failures) or "ok", values)


def evaluate_all(scenario, run) -> list[AssertionResult]:
    sig = signals(run)
    return [evaluate(a, sig) for a in scenario.assertions]
