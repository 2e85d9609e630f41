"""The time-synced plots: which signals, in which panel, in which units, for both renderers.

Each `Signal` takes one series of the flight (flight.py) and gives one curve; the snapshot
draws whole curves, the interactive viewer logs them sample by sample (replay) or as they
arrive (live). A panel shows only the signals the flight has.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from .flight import Flight, quat_to_euler

DEG = 180.0 / math.pi


@dataclass(frozen=True)
class Signal:
    panel: str  # panel key
    label: str
    series: str  # flight series name
    extract: object  # (n, k) values -> (n,) curve
    color: tuple
    dashed: bool = False

    @property
    def key(self) -> str:
        """The label as one entity-path part: letters, digits and underscores."""
        return re.sub(r"[^A-Za-z0-9]+", "_", self.label).strip("_")


@dataclass(frozen=True)
class Panel:
    key: str
    title: str
    unit: str


PANELS = (Panel("attitude", "attitude and setpoint", "deg"), Panel("rates", "body rates and setpoint", "deg/s"),
          Panel("position", "position NED and setpoint", "m"), Panel("rotors", "rotors", ""),
          Panel("battery", "battery", "V, %"))

_R, _G, _B = (214, 39, 40), (44, 160, 44), (31, 119, 180)
_ROTOR = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40))


def _euler(i):
    return lambda v: quat_to_euler(v)[:, i] * DEG


def _col(i, scale=1.0):
    return lambda v: np.asarray(v, dtype=float).reshape(len(v), -1)[:, i] * scale


def _scalar(scale=1.0):
    return lambda v: np.asarray(v, dtype=float).reshape(len(v)) * scale


SIGNALS = (
    *(Signal("attitude", n, "q_wxyz", _euler(i), c)
      for i, (n, c) in enumerate(zip(("roll", "pitch", "yaw"), (_R, _G, _B)))),
    *(Signal("attitude", n + " sp", "q_sp_wxyz", _euler(i), c, True)
      for i, (n, c) in enumerate(zip(("roll", "pitch", "yaw"), (_R, _G, _B)))),
    *(Signal("rates", n, "rates_frd_rad_s", _col(i, DEG), c) for i, (n, c) in enumerate(zip("pqr", (_R, _G, _B)))),
    *(Signal("rates", n + " sp", "rates_sp_frd_rad_s", _col(i, DEG), c, True)
      for i, (n, c) in enumerate(zip("pqr", (_R, _G, _B)))),
    *(Signal("position", n, "pos_ned_m", _col(i), c) for i, (n, c) in enumerate(zip("NED", (_R, _G, _B)))),
    *(Signal("position", n + " sp", "pos_sp_ned_m", _col(i), c, True)
      for i, (n, c) in enumerate(zip("NED", (_R, _G, _B)))),
    *(Signal("rotors", f"w{i + 1} rad/s", "rotor_rad_s", _col(i), _ROTOR[i]) for i in range(4)),
    *(Signal("rotors", f"u{i + 1} x1000", "rotor_cmd", _col(i, 1000.0), _ROTOR[i], True) for i in range(4)),
    Signal("battery", "voltage V", "battery_v", _scalar(), _B),
    Signal("battery", "charge %", "battery_pct", _scalar(), _G, True),
)


def signals_of(flight: Flight) -> list[Signal]:
    """The signals this flight can show (rotor commands only where there are no rotor speeds)."""
    out = [s for s in SIGNALS if flight.has(s.series)]
    if flight.has("rotor_rad_s"):
        out = [s for s in out if s.series != "rotor_cmd"]
    return out


def curve(flight: Flight, sig: Signal) -> tuple[np.ndarray, np.ndarray]:
    s = flight.series[sig.series]
    return s.t_s, sig.extract(s.values)


def panels_of(flight: Flight) -> list[tuple[Panel, list[Signal]]]:
    sigs = signals_of(flight)
    return [(p, [s for s in sigs if s.panel == p.key]) for p in PANELS if any(s.panel == p.key for s in sigs)]
