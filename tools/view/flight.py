"""The viewer's data model: one flight as named time series plus what it flew around.

Every source (a `--log-dir`, a .tlog, a live MAVLink link; a ULog reader would be one more)
produces a `Flight`; the scene (`scene.py`), the plots (`plots.py`), the snapshot and the
interactive viewer read only this. Frames and units as everywhere: world NED (m, relative to
the local origin), body FRD, quaternions w-first, vehicle time in seconds.

Series names (each optional; a source fills what it has):

| name | shape | meaning |
| --- | --- | --- |
| `pos_ned_m`, `vel_ned_m_s` | (n, 3) | the vehicle's estimate |
| `q_wxyz` | (n, 4) | attitude (body FRD -> world NED) |
| `rates_frd_rad_s` | (n, 3) | body rates |
| `pos_sp_ned_m` | (n, 3) | position setpoint (NaN where unset) |
| `q_sp_wxyz` | (n, 4) | attitude setpoint |
| `rates_sp_frd_rad_s` | (n, 3) | rate setpoint |
| `pos_true_ned_m`, `q_true_wxyz` | | the plant's ground truth (simulated flights) |
| `rotor_rad_s` | (n, k) | rotor speeds (the plant) |
| `rotor_cmd` | (n, k) | motor commands, 0..1 |
| `battery_v`, `battery_pct` | (n,) | battery voltage and charge left |
| `armed` | (n,) | 1 armed, 0 disarmed |
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

EARTH_RADIUS_M = 6378137.0


class ViewInputError(ValueError):
    """A source cannot be read: the message names the file and what is wrong with it."""


@dataclass(frozen=True)
class Series:
    t_s: np.ndarray  # (n,) increasing vehicle time
    values: np.ndarray  # (n,) or (n, k)

    def at(self, t_s: float):
        """The latest sample at or before t (the first one before the series starts)."""
        i = int(np.searchsorted(self.t_s, t_s, side="right")) - 1
        return self.values[max(i, 0)]

    def until(self, t_s: float) -> "Series":
        n = int(np.searchsorted(self.t_s, t_s, side="right"))
        return Series(self.t_s[:n], self.values[:n])


@dataclass(frozen=True)
class MissionItem:
    seq: int
    command: int  # MAV_CMD
    ned_m: tuple | None  # where it is, None for items without a place (RTL, delays, ...)
    label: str


@dataclass(frozen=True)
class Region:
    """A geofence or obstacle outline: a polygon (k, 2) N/E or a circle, between two depths."""

    kind: str  # "fence-inclusion", "fence-exclusion", "obstacle"
    polygon_ne_m: np.ndarray | None = None
    center_ne_m: tuple | None = None
    radius_m: float | None = None
    top_d_m: float = -10.0  # NED down of the top
    bottom_d_m: float = 0.0


@dataclass(frozen=True)
class Rotor:
    x_m: float  # body FRD
    y_m: float
    spin: int  # +1 counter-clockwise seen from above (PX4)


# A generic quad X (PX4 motor order) for vehicles whose geometry the source does not carry.
GENERIC_QUAD_X = (Rotor(0.177, 0.177, 1), Rotor(-0.177, -0.177, 1), Rotor(0.177, -0.177, -1),
                  Rotor(-0.177, 0.177, -1))


@dataclass
class Flight:
    series: dict = field(default_factory=dict)  # name -> Series
    home_ned_m: tuple | None = None
    home_lla: tuple | None = None  # lat_deg, lon_deg, alt_amsl_m
    mission: list = field(default_factory=list)  # MissionItem
    regions: list = field(default_factory=list)  # Region
    rotors: tuple = GENERIC_QUAD_X
    airframe: str | None = None
    source: str = ""
    messages: list = field(default_factory=list)  # (t_s, severity, text)

    def has(self, name: str) -> bool:
        s = self.series.get(name)
        return s is not None and len(s.t_s) > 0

    def t_range_s(self) -> tuple[float, float]:
        s = self.series.get("pos_ned_m")
        if s is None or not len(s.t_s):
            raise ViewInputError(f"{self.source}: no vehicle position in it")
        return float(s.t_s[0]), float(s.t_s[-1])

    def pose_at(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(position NED m, attitude q_wxyz) at t."""
        pos = np.asarray(self.series["pos_ned_m"].at(t_s), dtype=float)
        q = self.series.get("q_wxyz")
        return pos, (np.asarray(q.at(t_s), dtype=float) if q is not None and len(q.t_s) else np.array([1.0, 0, 0, 0]))

    def value_at(self, name: str, t_s: float):
        s = self.series.get(name)
        return None if s is None or not len(s.t_s) else s.at(t_s)


def series(t_s, values) -> Series:
    t = np.asarray(t_s, dtype=float)
    v = np.asarray(values, dtype=float)
    order = np.argsort(t, kind="stable")
    return Series(t[order], v[order])


def lla_to_ned(lat_deg: float, lon_deg: float, alt_amsl_m: float, ref_lla: tuple, ref_ned_m=(0.0, 0.0, 0.0)):
    """Local NED of a geodetic point, from a reference point whose NED is known (flat earth:
    fine over the few kilometres a multicopter flight spans)."""
    lat0, lon0, alt0 = ref_lla
    n = math.radians(lat_deg - lat0) * EARTH_RADIUS_M
    e = math.radians(lon_deg - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0))
    return (ref_ned_m[0] + n, ref_ned_m[1] + e, ref_ned_m[2] - (alt_amsl_m - alt0))


def quat_to_matrix(q_wxyz) -> np.ndarray:
    """Rotation matrix body FRD -> world NED of a unit quaternion (w, x, y, z)."""
    w, x, y, z = (float(v) for v in q_wxyz)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def quat_to_euler(q: np.ndarray) -> np.ndarray:
    """(n, 4) w-first quaternions -> (n, 3) roll, pitch, yaw in rad (ZYX, as PX4)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=1)
