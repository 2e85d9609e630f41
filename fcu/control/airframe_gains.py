"""Per-airframe parameters for the launcher: the vehicle model (VEH_*, CA_*, MPC_THR_HOVER)
from the plant's numbers, and gain overrides where the defaults do not fit.

The fcu never imports sim; the launcher (tools/) reads the airframe file and calls
``model_params(...)`` with plain numbers, then applies ``GAIN_OVERRIDES.get(name, {})``::

    from fcuemu.fcu.control.airframe_gains import airframe_params
    params.set_defaults(airframe_params("seed003", mass_kg=..., ...))

or, with the plant's ``sim.airframe.Airframe`` object ``af`` at hand (duck-typed, no import)::

    params.set_defaults(airframe_params_from(af))
"""

from __future__ import annotations

import math

G = 9.80665

# Gains that differ from the parameter defaults, per stock airframe (see README.md for
# the step responses they give). Empty = the defaults fit.
GAIN_OVERRIDES: dict[str, dict[str, float]] = {
    "luukkonen": {},
    "seed000": {},
    "seed001": {},
    "seed003": {},
}

# Seed 000's published gains, as printed (Table II: PID, Table III: backstepping) with its
# airframe (Table I). Kept for reference and for the tests that show which are unusable.
SEED000_TABLES = {
    "pid": {"Kp_phi": 280.55, "Kd_phi": 6.15, "Kd_psi": 0.95, "Kp_x": 10.0, "Kd_x": 3.0,
            "Kp_y": 10.0, "Kd_y": 3.0, "Kp_z": 2.83e5, "Kd_z": 6.15e3},
    "backstepping": {"c1": 27.79, "c2": 285.74, "c3": 4.70, "c4": 45.02, "c5": 4.55, "c6": 21.67},
    "airframe": {"m": 0.55, "Ix": 7.2e-3, "Iy": 7.2e-3, "Iz": 1.1e-2, "Jr": 6.3e-5, "l": 0.2},
}

# Seed 000's gains as parameter presets, where usable at 250 Hz with 20-30 ms motor lag
# (README.md, "Seed gains"): Table III's pitch (c3, c4) and yaw (c5, c6) pairs as published;
# its roll pair (c1 = 27.79, c2 = 285.74: a pole near -286 rad/s, phase margin < 0 with the
# motor lag) limit-cycles, so roll takes the pitch pair (Ix = Iy in seed 000). Table II's
# attitude PID (Kp 280.55, Kd 6.15 -> 88 rad/s as thrust difference on l = 0.2 m, 197 rad/s as
# torque) and altitude gains (Kp_z 2.83e5) are unusable; its x/y PD (Kp 10, Kd 3) would need
# MPC_XY_P = 3.33, outside PX4's range, and overshoots ~30 %: no presets for those.
SEED000_PRESETS: dict[str, dict[str, float]] = {
    "backstepping": {"ATT_CTRL_MODE": 2, "BS_C1": 4.70, "BS_C2": 45.02, "BS_C3": 4.70, "BS_C4": 45.02,
                     "BS_C5": 4.55, "BS_C6": 21.67},
}


def model_params(mass_kg: float, inertia_kg_m2, rotors, omega_max_rad_s: float,
                 omega_min_rad_s: float = 0.0, rotor_inertia_kg_m2: float = 0.0) -> dict[str, float]:
    """VEH_*, CA_* and MPC_THR_HOVER for a vehicle.

    ``rotors``: PX4 motor order, each ``(x_m, y_m, z_m, spin, kt, kq)`` with spin +1 for CCW
    seen from above, kt in N/(rad/s)^2 and kq in N m/(rad/s)^2 (thrust = kt w^2, w = u w_max).
    """
    ixx, iyy, izz = inertia_kg_m2
    out: dict[str, float] = {
        "VEH_MASS": mass_kg, "VEH_IXX": ixx, "VEH_IYY": iyy, "VEH_IZZ": izz,
        "VEH_JR": rotor_inertia_kg_m2, "VEH_W_MAX": omega_max_rad_s,
        "CA_ROTOR_COUNT": len(rotors),
        "CA_MOT_IDLE": (omega_min_rad_s / omega_max_rad_s) if omega_max_rad_s > 0 else 0.0,
    }
    ct_sum = 0.0
    for n, (x, y, z, spin, kt, kq) in enumerate(rotors):
        ct = kt * omega_max_rad_s ** 2
        ct_sum += ct
        out[f"CA_ROTOR{n}_PX"] = x
        out[f"CA_ROTOR{n}_PY"] = y
        out[f"CA_ROTOR{n}_PZ"] = z
        out[f"CA_ROTOR{n}_CT"] = ct
        out[f"CA_ROTOR{n}_KM"] = math.copysign(kq / kt, spin) if kt > 0 else 0.0
    if ct_sum > 0:
        out["MPC_THR_HOVER"] = min(0.8, max(0.1, mass_kg * G / ct_sum))
    return out


def airframe_params(name: str, **model) -> dict[str, float]:
    """``model_params(**model)`` plus the gain overrides of the stock airframe ``name``."""
    out = model_params(**model)
    out.update(GAIN_OVERRIDES.get(name, {}))
    return out


def airframe_params_from(af) -> dict[str, float]:
    """The same, from an object shaped like ``sim.airframe.Airframe`` (read by attribute)."""
    rotors = [(r.x_m, r.y_m, r.z_m, r.spin, r.kt_n_per_rad2_s2, r.kq_nm_per_rad2_s2) for r in af.rotors]
    return airframe_params(af.name, mass_kg=af.mass_kg, inertia_kg_m2=af.inertia_kg_m2, rotors=rotors,
                           omega_max_rad_s=af.omega_max_rad_s, omega_min_rad_s=af.omega_min_rad_s,
                           rotor_inertia_kg_m2=af.rotor_inertia_kg_m2)
