"""Battery state of charge from the measured voltage and current (PX4's battery library, simplified).

remaining = blend of a load-compensated voltage estimate (open-circuit voltage =
V + I * BAT_R_INTERNAL, linear between BAT_V_EMPTY and BAT_V_CHARGED per cell) and,
when BAT_CAPACITY is known, the charge drawn so far (coulomb counting); the lower of
the two wins, as a conservative pilot would read it.
"""

from __future__ import annotations

import math

from .topics import BatterySample, BatteryState


class BatteryEstimator:
    def __init__(self, params):
        self.params = params
        self.state = BatteryState()
        self._filtered_v = None

    def update(self, sample: BatterySample) -> BatteryState:
        """The new state after `sample` (stamped with the time it belongs to)."""
        p = self.params
        s = self.state
        if not math.isfinite(sample.voltage_v):
            return s
        dt = 0.0 if s.time_us < 0 else max(0.0, (sample.time_us - s.time_us) / 1e6)
        consumed_mah = s.consumed_mah + max(0.0, sample.current_a) * dt / 3.6
        cells = p["BAT_N_CELLS"]
        v_oc = sample.voltage_v + sample.current_a * p["BAT_R_INTERNAL"]
        self._filtered_v = v_oc if self._filtered_v is None else self._filtered_v + 0.1 * (v_oc - self._filtered_v)
        v_cell = self._filtered_v / cells
        by_voltage = (v_cell - p["BAT_V_EMPTY"]) / max(1e-3, p["BAT_V_CHARGED"] - p["BAT_V_EMPTY"])
        by_voltage = min(1.0, max(0.0, by_voltage))
        remaining = by_voltage
        if p["BAT_CAPACITY"] > 0:
            remaining = min(remaining, max(0.0, 1.0 - consumed_mah / p["BAT_CAPACITY"]))
        self.state = BatteryState(True, sample.voltage_v, sample.current_a, consumed_mah, remaining, sample.time_us)
        return self.state
