"""LiPo battery: open-circuit voltage vs state of charge, sag I R, drain by coulomb counting.

Electrical power = shaft power / efficiency (sim.motors.shaft_power_w) + avionics. With pack
open-circuit voltage E(soc) and internal resistance R, the terminal voltage V and current I
satisfy V = E - R I and I = P / V + I_avionics, so V^2 - (E - R I_av) V + R P = 0 and
V = (E' + sqrt(E'^2 - 4 R P)) / 2 with E' = E - R I_av (the stable root). Past the pack's
maximum power (negative discriminant) V is held at E' / 2. Thrust does not depend on voltage.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

from .airframe import BatteryParams

# Typical LiPo cell open-circuit curve, normalised: (soc, (V - V_empty) / (V_full - V_empty)).
# assumed: shape of a 1C-rested LiPo discharge curve (3.27 V empty ... 4.20 V full).
_OCV = ((0.0, 0.0), (0.05, 0.366), (0.1, 0.452), (0.2, 0.495), (0.3, 0.538), (0.4, 0.559),
        (0.5, 0.591), (0.6, 0.645), (0.7, 0.699), (0.8, 0.763), (0.9, 0.849), (1.0, 1.0))


class BatteryReading(NamedTuple):
    voltage_v: float
    current_a: float
    remaining: float  # 0..1
    consumed_mah: float


def open_circuit_voltage(params: BatteryParams, soc: float) -> float:
    """Pack open-circuit voltage (V) at state of charge soc (0..1, clamped)."""
    s = 0.0 if soc < 0.0 else (1.0 if soc > 1.0 else soc)
    for (s0, v0), (s1, v1) in zip(_OCV, _OCV[1:]):
        if s <= s1:
            frac = v0 + (v1 - v0) * (s - s0) / (s1 - s0)
            break
    return params.cells * (params.cell_v_empty + frac * (params.cell_v_full - params.cell_v_empty))


def terminal(params: BatteryParams, soc: float, shaft_power_w: float) -> tuple[float, float]:
    """(voltage V, current A) delivering shaft_power_w at state of charge soc."""
    e = open_circuit_voltage(params, soc)
    r = params.r_internal_ohm
    p = max(0.0, shaft_power_w) / params.efficiency
    i_av = params.avionics_current_a
    if r <= 0.0:
        return e, p / e + i_av
    e1 = e - r * i_av
    disc = e1 * e1 - 4.0 * r * p
    v = 0.5 * (e1 + math.sqrt(disc)) if disc > 0.0 else 0.5 * e1
    return v, (e - v) / r


class Battery:
    """State: consumed charge. step() integrates the current over dt (forward Euler)."""

    def __init__(self, params: BatteryParams, initial_soc: float = 1.0):
        self.params = params
        self.nominal = params
        self.failed_cells = 0
        self.capacity_mah = params.capacity_mah
        self.consumed_mah = (1.0 - min(1.0, max(0.0, initial_soc))) * params.capacity_mah
        self._initial_consumed = self.consumed_mah
        self.voltage_v, self.current_a = terminal(params, self.soc, 0.0)

    def set_failed_cells(self, n: int) -> None:
        """n cells short-circuited (failure battery wrong): the pack's voltage loses them, the
        charge and internal resistance per remaining cell stay; 0 restores the pack."""
        n = max(0, min(int(n), self.nominal.cells - 1))
        self.failed_cells = n
        self.params = replace(self.nominal, cells=self.nominal.cells - n,
                              r_internal_ohm=self.nominal.r_internal_ohm * (self.nominal.cells - n) / self.nominal.cells)

    @property
    def soc(self) -> float:
        return max(0.0, 1.0 - self.consumed_mah / self.capacity_mah)

    def step(self, shaft_power_w: float, dt_s: float) -> None:
        v, i = terminal(self.params, self.soc, shaft_power_w)
        self.voltage_v, self.current_a = v, i
        self.consumed_mah += i * dt_s / 3.6  # A s -> mAh

    def reading(self) -> BatteryReading:
        return BatteryReading(self.voltage_v, self.current_a, self.soc, self.consumed_mah - self._initial_consumed)
