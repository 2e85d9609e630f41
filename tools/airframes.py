"""The firmware's airframe configuration, derived from the plant's airframe file.

PX4 keeps geometry and tuning in its airframe scripts (CA_ROTOR*, gains); the fcu
never reads the sim's files (MAVLink is the only coupling), so the launcher
translates: `model_params` gives the firmware's vehicle model (VEH_*, CA_*,
MPC_THR_HOVER) from the plant's numbers, `airframe_params` adds the per-airframe gain
overrides, and `fcu_defaults` adds what the firmware reads from other places on a real
vehicle: the battery (BAT_*, PX4's battery setup) and the magnetic declination (PX4
looks it up in its world magnetic model; we take it from the field the plant
simulates). A user's `--params` file still wins over all of it::

    params.set_defaults(fcu_defaults("seed003"))
    params.set_defaults(airframe_params("seed003", mass_kg=..., ...))   # plain numbers
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from fcuemu.fcu.params.defs.ca import ROTOR_PARAMS  # the firmware's per-rotor parameters, PX4 motor order
from fcuemu.sim.airframe import Airframe, list_airframes, load_airframe

if TYPE_CHECKING:  # the launcher never loads the plant itself
    from fcuemu.sim.plant import PlantConfig

G = 9.80665

# Gains that differ from the parameter defaults, per stock airframe (see fcu/control/README.md
# for the step responses they give). Empty = the defaults fit.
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
# (fcu/control/README.md, "Seed gains"): Table III's pitch (c3, c4) and yaw (c5, c6) pairs as
# published; its roll pair (c1 = 27.79, c2 = 285.74: a pole near -286 rad/s, phase margin < 0
# with the motor lag) limit-cycles, so roll takes the pitch pair (Ix = Iy in seed 000). Table
# II's attitude PID (Kp 280.55, Kd 6.15 -> 88 rad/s as thrust difference on l = 0.2 m, 197 rad/s
# as torque) and altitude gains (Kp_z 2.83e5) are unusable; its x/y PD (Kp 10, Kd 3) would need
# MPC_XY_P = 3.33, outside PX4's range, and overshoots ~30 %: no presets for those.
SEED000_PRESETS: dict[str, dict[str, float]] = {
    "backstepping": {"ATT_CTRL_MODE": 2, "BS_C1": 4.70, "BS_C2": 45.02, "BS_C3": 4.70, "BS_C4": 45.02,
                     "BS_C5": 4.55, "BS_C6": 21.67},
}

# Table III exactly as printed, for the seed's own assumption: ideal motors (its inputs are rotor
# speeds). With ideal motors at 250 Hz the roll pair flies (phase margin 47 deg, pole -27.7 rad/s);
# with the 20 ms lag it does not (phase margin -3 deg, the limit cycle above).
SEED000_TABLE3: dict[str, dict[str, float]] = {
    "backstepping": {"ATT_CTRL_MODE": 2, **{f"BS_C{i}": SEED000_TABLES["backstepping"][f"c{i}"] for i in range(1, 7)}},
}

# Scenario presets (`preset = NAME`): name -> controller -> parameters.
PRESETS: dict[str, dict[str, dict[str, float]]] = {"seed000": SEED000_PRESETS, "seed000-table3": SEED000_TABLE3}



def model_params(mass_kg: float, inertia_kg_m2, rotors, omega_max_rad_s: float,
                 omega_min_rad_s: float = 0.0, rotor_inertia_kg_m2: float = 0.0) -> dict[str, float]:
    """VEH_*, CA_* and MPC_THR_HOVER for a vehicle.

    ``rotors``: PX4 motor order, each ``(x_m, y_m, z_m, spin, kt, kq)`` with spin +1 for CCW
    seen from above, kt in N/(rad/s)^2 and kq in N m/(rad/s)^2 (thrust = kt w^2, w = u w_max).
    """
    if len(rotors) > len(ROTOR_PARAMS):
        raise ValueError(f"{len(rotors)} rotors: the firmware has parameters for {len(ROTOR_PARAMS)}")
    ixx, iyy, izz = inertia_kg_m2
    out: dict[str, float] = {
        "VEH_IXX": ixx, "VEH_IYY": iyy, "VEH_IZZ": izz, "VEH_JR": rotor_inertia_kg_m2,
        "VEH_W_MAX": omega_max_rad_s,
        "CA_ROTOR_COUNT": len(rotors),
        "CA_MOT_IDLE": (omega_min_rad_s / omega_max_rad_s) if omega_max_rad_s > 0 else 0.0,
    }
    ct_sum = 0.0
    for (x, y, z, spin, kt, kq), (px, py, pz, ct_name, km_name) in zip(rotors, ROTOR_PARAMS):
        ct = kt * omega_max_rad_s ** 2
        ct_sum += ct
        out[px] = x
        out[py] = y
        out[pz] = z
        out[ct_name] = ct
        out[km_name] = math.copysign(kq / kt, spin) if kt > 0 else 0.0
    if ct_sum > 0:
        out["MPC_THR_HOVER"] = min(0.8, max(0.1, mass_kg * G / ct_sum))
    return out


def airframe_params(name: str, **model) -> dict[str, float]:
    """``model_params(**model)`` plus the gain overrides of the stock airframe ``name``."""
    out = model_params(**model)
    out.update(GAIN_OVERRIDES.get(name, {}))
    return out


def airframe_params_from(af: Airframe) -> dict[str, float]:
    """The same, from the plant's airframe."""
    rotors = [(r.x_m, r.y_m, r.z_m, r.spin, r.kt_n_per_rad2_s2, r.kq_nm_per_rad2_s2) for r in af.rotors]
    return airframe_params(af.name, mass_kg=af.mass_kg, inertia_kg_m2=af.inertia_kg_m2, rotors=rotors,
                           omega_max_rad_s=af.omega_max_rad_s, omega_min_rad_s=af.omega_min_rad_s,
                           rotor_inertia_kg_m2=af.rotor_inertia_kg_m2)


def fcu_defaults(airframe: str | Airframe, plant_config: PlantConfig | None = None) -> dict:
    """Everything the launcher sets as the firmware's defaults for this airframe."""
    af = load_airframe(airframe) if not isinstance(airframe, Airframe) else airframe
    out = airframe_params_from(af)
    b = af.battery
    out.update({"BAT_N_CELLS": b.cells, "BAT_CAPACITY": b.capacity_mah, "BAT_V_CHARGED": b.cell_v_full,
                "BAT_V_EMPTY": b.cell_v_empty, "BAT_R_INTERNAL": b.r_internal_ohm})
    if plant_config is None:  # the plant's default field (sim/plant.py PlantConfig), without loading the plant
        from fcuemu.sim.environment import ZURICH_MAG_NED_GAUSS as field
    else:
        field = plant_config.mag_field_ned_gauss
    bn, be, _ = field
    out["ATT_MAG_DECL"] = math.degrees(math.atan2(be, bn))
    return out


def airframe_arg(text: str) -> str:
    """An argparse type: a stock airframe name or an existing file (a "did you mean" otherwise)."""
    from fcuemu.iolib.argtypes import name_or_file

    return name_or_file("airframe", list_airframes)(text)
