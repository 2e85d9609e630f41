"""The firmware's airframe configuration, derived from the plant's airframe file.

PX4 keeps geometry and tuning in its airframe scripts (CA_ROTOR*, gains); the fcu
never reads the sim's files (MAVLink is the only coupling), so the launcher
translates with the firmware's own `airframe_params_from` (CA_ROTOR*, VEH_*,
MPC_THR_HOVER, per-airframe gain overrides) and adds what the firmware reads from
other places on a real vehicle: the battery (BAT_*, PX4's battery setup) and the
magnetic declination (PX4 looks it up in its world magnetic model; we take it from
the field the plant simulates). A user's `--params` file still wins over all of it.
"""

from __future__ import annotations

import math

from fcuemu.fcu.control.airframe_gains import airframe_params_from
from fcuemu.sim.airframe import Airframe, load_airframe
from fcuemu.sim.plant import PlantConfig


def fcu_defaults(airframe: str | Airframe, plant_config: PlantConfig | None = None) -> dict:
    af = load_airframe(airframe) if not isinstance(airframe, Airframe) else airframe
    out = airframe_params_from(af)
    b = af.battery
    out.update({"BAT_N_CELLS": b.cells, "BAT_CAPACITY": b.capacity_mah, "BAT_V_CHARGED": b.cell_v_full,
                "BAT_V_EMPTY": b.cell_v_empty, "BAT_R_INTERNAL": b.r_internal_ohm})
    bn, be, _ = (plant_config or PlantConfig()).mag_field_ned_gauss
    out["ATT_MAG_DECL"] = math.degrees(math.atan2(be, bn))
    return out
