"""WGS84 geodesy: geodetic <-> ECEF <-> local NED around a home point. Exact, no flat-earth terms.

Heights are ellipsoidal; the plant treats them as AMSL (assumed: geoid = ellipsoid, a constant
offset that a single flying area does not notice). ECEF -> geodetic is Heikkinen's closed form
(exact to floating point), so NED -> geodetic -> NED round trips to well under a millimetre.
"""

from __future__ import annotations

import math

WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_B = WGS84_A * (1.0 - WGS84_F)
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
WGS84_EP2 = (WGS84_A ** 2 - WGS84_B ** 2) / WGS84_B ** 2


def geodetic_to_ecef(lat_deg: float, lon_deg: float, h_m: float) -> tuple[float, float, float]:
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    sl, cl = math.sin(lat), math.cos(lat)
    n = WGS84_A / math.sqrt(1.0 - WGS84_E2 * sl * sl)
    return ((n + h_m) * cl * math.cos(lon), (n + h_m) * cl * math.sin(lon), (n * (1.0 - WGS84_E2) + h_m) * sl)


def ecef_to_geodetic(x: float, y: float, z: float) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, h_m) from ECEF (m): Heikkinen (1982) closed form."""
    a, b, e2, ep2 = WGS84_A, WGS84_B, WGS84_E2, WGS84_EP2
    p = math.hypot(x, y)
    if p < 1e-9:  # on the polar axis
        return (90.0 if z >= 0 else -90.0), 0.0, abs(z) - b
    f54 = 54.0 * b * b * z * z
    g = p * p + (1.0 - e2) * z * z - e2 * (a * a - b * b)
    c = e2 * e2 * f54 * p * p / (g * g * g)
    s = (1.0 + c + math.sqrt(c * c + 2.0 * c)) ** (1.0 / 3.0)
    k = s + 1.0 + 1.0 / s
    pp = f54 / (3.0 * k * k * g * g)
    q = math.sqrt(1.0 + 2.0 * e2 * e2 * pp)
    r0 = (-(pp * e2 * p) / (1.0 + q)
          + math.sqrt(max(0.0, 0.5 * a * a * (1.0 + 1.0 / q) - pp * (1.0 - e2) * z * z / (q * (1.0 + q))
                          - 0.5 * pp * p * p)))
    t = p - e2 * r0
    u = math.sqrt(t * t + z * z)
    v = math.sqrt(t * t + (1.0 - e2) * z * z)
    z0 = b * b * z / (a * v)
    h = u * (1.0 - b * b / (a * v))
    return math.degrees(math.atan2(z + ep2 * z0, p)), math.degrees(math.atan2(y, x)), h


class LocalFrame:
    """NED tangent frame at a home point (lat_deg, lon_deg, alt_m)."""

    def __init__(self, lat_deg: float, lon_deg: float, alt_m: float):
        if not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0 and math.isfinite(alt_m)):
            raise ValueError(f"bad home position {lat_deg}, {lon_deg}, {alt_m}")
        self.lat_deg, self.lon_deg, self.alt_m = lat_deg, lon_deg, alt_m
        self.origin = geodetic_to_ecef(lat_deg, lon_deg, alt_m)
        lat, lon = math.radians(lat_deg), math.radians(lon_deg)
        sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
        # Columns: north, east, down unit vectors in ECEF.
        self.n = (-sl * co, -sl * so, cl)
        self.e = (-so, co, 0.0)
        self.d = (-cl * co, -cl * so, -sl)

    def ned_to_ecef(self, n: float, e: float, d: float) -> tuple[float, float, float]:
        o, un, ue, ud = self.origin, self.n, self.e, self.d
        return (o[0] + n * un[0] + e * ue[0] + d * ud[0],
                o[1] + n * un[1] + e * ue[1] + d * ud[1],
                o[2] + n * un[2] + e * ue[2] + d * ud[2])

    def ecef_to_ned(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        dx, dy, dz = x - self.origin[0], y - self.origin[1], z - self.origin[2]
        un, ue, ud = self.n, self.e, self.d
        return (un[0] * dx + un[1] * dy + un[2] * dz,
                ue[0] * dx + ue[1] * dy + ue[2] * dz,
                ud[0] * dx + ud[1] * dy + ud[2] * dz)

    def ned_to_geodetic(self, n: float, e: float, d: float) -> tuple[float, float, float]:
        """(lat_deg, lon_deg, alt_m) of a NED point (m)."""
        return ecef_to_geodetic(*self.ned_to_ecef(n, e, d))

    def geodetic_to_ned(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        return self.ecef_to_ned(*geodetic_to_ecef(lat_deg, lon_deg, alt_m))
