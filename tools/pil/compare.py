"""Signal-by-signal comparison of a MIL run and a PIL run (Simulink SIL/PIL manager style).

Signals are compared per control step (both runs have one row per 4 ms period). A sample
passes when |pil - mil| <= abs + rel * |mil| (NaN equals NaN). Per signal: max absolute
error, RMS error, first time out of tolerance; a group passes when all its signals do.

Default tolerances, and why. The MIL runner hands the firmware exactly what the wire
carries (float fields rounded to float32, integer units for GPS and battery, float32
command parameters and setpoints), so a correct deployment reproduces MIL bit for bit,
as ArduPilot's replay check demands (measured: zero difference on every built-in
scenario). Without that quantization each input would differ by at most half a float32
ulp, a relative 2^-24 = 6e-8 (0.6 um at 10 m, 0.6 um/s^2 on a 9.8 m/s^2 accelerometer
reading), but the closed loop does not keep the difference that small: threshold
decisions (GPS gating, saturation) and sensor-noise-driven manoeuvres amplify it, and
`fcuemu pil --mil-unquantized` measures at most 3.3 mm in position, 2.6 mm/s, 2.8e-4 in
the quaternion, 3.4e-3 rad/s in the rates, 1.9 rad/s in a rotor and 2.2e-3 in a normalized
actuator command over the built-in scenarios. The defaults below sit about 3x above those
worst cases, so the comparison also passes when MIL does not model the wire, while a real
deployment fault (a 10 % gain change, a dropped or reordered sample, a unit slip) leaves
them within a fraction of a second (tests/tools/pil). Mode, arming and landed flags must
match exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# group -> (source, columns, default abs tolerance, default rel tolerance, unit)
GROUPS = {
    "position": ("sim", ("x", "y", "z"), 1e-2, 0.0, "m"),
    "velocity": ("sim", ("vx", "vy", "vz"), 1e-2, 0.0, "m/s"),
    "attitude": ("sim", ("qw", "qx", "qy", "qz"), 1e-3, 0.0, "(quaternion)"),
    "rates": ("sim", ("p", "q", "r"), 1e-2, 0.0, "rad/s"),
    "rotors": ("sim", ("w1", "w2", "w3", "w4"), 5.0, 0.0, "rad/s"),
    "estimate": ("fcu", ("x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r"), 1e-2, 0.0,
                 "(SI)"),
    "setpoints": ("fcu", ("sp_x", "sp_y", "sp_z", "sp_vx", "sp_vy", "sp_vz", "sp_yaw", "att_qw", "att_qx",
                          "att_qy", "att_qz", "thrust", "rate_sp_p", "rate_sp_q", "rate_sp_r"), 1e-2, 0.0, "(SI)"),
    "actuators": ("fcu", ("torque_x", "torque_y", "torque_z", "u1", "u2", "u3", "u4"), 1e-2, 0.0,
                  "(normalized)"),
    "modes": ("fcu", ("armed", "nav_main", "nav_sub", "landed"), 0.0, 0.0, ""),
}


@dataclass
class SignalResult:
    group: str
    signal: str
    max_abs_error: float
    rms_error: float
    first_out_s: float | None  # vehicle time of the first sample out of tolerance
    tol_abs: float
    tol_rel: float
    passed: bool


@dataclass
class Comparison:
    signals: list = field(default_factory=list)
    samples: int = 0
    length_mismatch: str = ""

    @property
    def passed(self) -> bool:
        return not self.length_mismatch and all(s.passed for s in self.signals)

    def groups(self) -> dict:
        out = {}
        for s in self.signals:
            g = out.setdefault(s.group, {"passed": True, "max_abs_error": 0.0, "signals": []})
            g["passed"] &= s.passed
            g["max_abs_error"] = max(g["max_abs_error"], s.max_abs_error)
            g["signals"].append(s.signal)
        return out

    def failures(self) -> list:
        """Signals out of tolerance, earliest divergence first (the likely culprit leads)."""
        return sorted((s for s in self.signals if not s.passed), key=lambda s: s.first_out_s)


def tolerances(overrides: dict | None) -> dict:
    """group -> (abs, rel) from the defaults and a scenario's [tolerances] table."""
    tol = {g: (a, r) for g, (_, _, a, r, _) in GROUPS.items()}
    for g, spec in (overrides or {}).items():
        if g not in tol:
            raise ValueError(f"tolerances: unknown signal group {g!r} (one of {sorted(tol)})")
        a, r = tol[g]
        tol[g] = (float(spec.get("abs", a)), float(spec.get("rel", r)))
    return tol


def compare(mil, pil, tol_overrides: dict | None = None) -> Comparison:
    """Compare two RunLogs (tools.scenario.runner.RunLog)."""
    tol = tolerances(tol_overrides)
    out = Comparison()
    n_mil, n_pil = len(mil.sim["t_us"]), len(pil.sim["t_us"])
    n = min(n_mil, n_pil, len(mil.fcu["t_us"]), len(pil.fcu["t_us"]))
    if n_mil != n_pil:
        out.length_mismatch = f"MIL has {n_mil} steps, PIL {n_pil}"
    out.samples = n
    t = mil.sim["t_us"][:n] / 1e6
    for group, (source, cols, _, _, _) in GROUPS.items():
        a_src, b_src = getattr(mil, source), getattr(pil, source)
        tol_abs, tol_rel = tol[group]
        for c in cols:
            a, b = a_src[c][:n], b_src[c][:n]
            both_nan = np.isnan(a) & np.isnan(b)
            err = np.where(both_nan, 0.0, np.abs(b - a))
            err = np.where(np.isnan(err), np.inf, err)
            limit = tol_abs + tol_rel * np.abs(np.nan_to_num(a))
            bad = np.nonzero(err > limit)[0]
            finite = err[np.isfinite(err)]
            out.signals.append(SignalResult(
                group, c, float(err.max()) if n else 0.0,
                float(np.sqrt(np.mean(finite * finite))) if len(finite) else 0.0,
                float(t[bad[0]]) if len(bad) else None, tol_abs, tol_rel, len(bad) == 0))
    return out
