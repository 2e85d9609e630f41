"""Environment: gravity, wind (constant + gusts), ground contact, ISA atmosphere, earth field.

Ground contact is a pure projection applied after each integration step (the equations of motion
stay smooth for solve_ivp): the ground is the plane z = 0 (home altitude). When a step ends at or
below it the vehicle is put on it at rest: z = 0, no velocity (inelastic, no bounce; static
friction, no sliding), level with its heading kept, no rotation. Lift-off needs no special case:
once thrust exceeds weight the step ends above the plane.
"""

from __future__ import annotations

import math

from .dynamics import PZ, QW, QX, QY, QZ, W1, G0
from .rng import NormalStream

# assumed: WMM2020 at Zurich (47.40 N, 8.55 E), 2024: declination +3.1 deg, inclination 63.3 deg,
# total 0.479 gauss. Held fixed over the flying area.
ZURICH_MAG_NED_GAUSS = (0.2149, 0.0116, 0.4279)

# ISA troposphere (ICAO Doc 7488).
ISA_P0_PA = 101325.0
ISA_T0_K = 288.15
ISA_LAPSE_K_M = 0.0065
ISA_EXP = G0 * 0.0289644 / (8.3144598 * ISA_LAPSE_K_M)  # g M / (R L) = 5.2559


def isa_pressure_pa(alt_amsl_m: float) -> float:
    """Static pressure (Pa) at a geopotential altitude (m) in the ISA troposphere."""
    return ISA_P0_PA * (1.0 - ISA_LAPSE_K_M * alt_amsl_m / ISA_T0_K) ** ISA_EXP


def isa_altitude_m(pressure_pa: float) -> float:
    """Pressure altitude (m) of a static pressure (Pa): the exact inverse of isa_pressure_pa."""
    return ISA_T0_K / ISA_LAPSE_K_M * (1.0 - (pressure_pa / ISA_P0_PA) ** (1.0 / ISA_EXP))


def isa_temperature_c(alt_amsl_m: float) -> float:
    return ISA_T0_K - ISA_LAPSE_K_M * alt_amsl_m - 273.15


class Wind:
    """Constant wind plus gusts: per axis a first-order Gauss-Markov process (Dryden-lite).

    g_{k+1} = a g_k + sigma sqrt(1 - a^2) n_k with a = exp(-dt / tau): stationary std sigma,
    correlation time tau, exact for any dt. The wind is held over each physics step.
    """

    def __init__(self, mean_ned_m_s, gust_std_m_s: float, tau_s: float, stream: NormalStream):
        self.stream = stream
        self.tau_s = tau_s
        self.gust = [0.0, 0.0, 0.0]
        self._dt = None
        self._a = self._b = 0.0
        self.set(mean_ned_m_s, gust_std_m_s)

    def set(self, mean_ned_m_s, gust_std_m_s: float) -> None:
        mn, me, md = (float(v) for v in mean_ned_m_s)
        if not (gust_std_m_s >= 0.0 and all(math.isfinite(v) for v in (mn, me, md))):
            raise ValueError(f"bad wind {mean_ned_m_s!r} / gust std {gust_std_m_s!r}")
        self.mean = (mn, me, md)
        self.gust_std = float(gust_std_m_s)
        if self.gust_std == 0.0:
            self.gust = [0.0, 0.0, 0.0]
        self._dt = None
        self.current = self._sum()

    def _sum(self) -> tuple[float, float, float]:
        g = self.gust
        m = self.mean
        return (m[0] + g[0], m[1] + g[1], m[2] + g[2])

    def step(self, dt_s: float) -> tuple[float, float, float]:
        """Advance the gusts by dt_s and return the wind (NED m/s) to hold over the next step."""
        if self.gust_std == 0.0:
            return self.current
        if dt_s != self._dt:
            self._dt = dt_s
            self._a = math.exp(-dt_s / self.tau_s)
            self._b = self.gust_std * math.sqrt(1.0 - self._a * self._a)
        a, b = self._a, self._b
        n1, n2, n3 = self.stream.take(3)
        g = self.gust
        g[0] = a * g[0] + b * n1
        g[1] = a * g[1] + b * n2
        g[2] = a * g[2] + b * n3
        self.current = self._sum()
        return self.current


def ground_contact(x: list, ground_z_m: float = 0.0) -> tuple[list, bool]:
    """(state, on_ground) after contact with the plane z = ground_z_m (NED, down positive).

    Pure: returns x itself when airborne (z above the plane), else a new list at rest on the
    plane, level with the same heading, rotors untouched.
    """
    if x[PZ] < ground_z_m:
        return x, False
    qw, qx, qy, qz = x[QW], x[QX], x[QY], x[QZ]
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return [x[0], x[1], float(ground_z_m), 0.0, 0.0, 0.0, math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw),
            0.0, 0.0, 0.0, *x[W1:]], True
