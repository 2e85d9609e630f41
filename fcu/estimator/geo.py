"""Geodetic <-> local NED: the azimuthal equidistant projection on a sphere (as PX4's map_projection).

Around a reference point (lat0, lon0) a point at great-circle angle c and bearing a maps to
north = R c cos(a), east = R c sin(a): distances and bearings from the reference are exact on the
sphere. With the spherical law of cosines cos c = sin(lat0) sin(lat) + cos(lat0) cos(lat) cos(dlon),
and the bearing's components (cos(lat0) sin(lat) - sin(lat0) cos(lat) cos(dlon), cos(lat) sin(dlon))
scaled by c / sin c. The inverse (Snyder, "Map Projections: A Working Manual", eqs. 20-14, 25-15)
walks c = |(x, y)| / R from the reference along that bearing.
Altitude is separate: down = ref_alt - alt.
"""

from __future__ import annotations

from math import acos, asin, atan2, cos, degrees, radians, sin, sqrt

EARTH_RADIUS_M = 6371000.0  # PX4's CONSTANTS_RADIUS_OF_EARTH (mean radius)


class MapProjection:
    """A fixed reference point; project() and reproject() are exact inverses up to rounding."""

    __slots__ = ("lat0_deg", "lon0_deg", "_lat0", "_lon0", "_sin_lat0", "_cos_lat0")

    def __init__(self, lat0_deg: float, lon0_deg: float):
        self.lat0_deg = lat0_deg
        self.lon0_deg = lon0_deg
        self._lat0 = radians(lat0_deg)
        self._lon0 = radians(lon0_deg)
        self._sin_lat0 = sin(self._lat0)
        self._cos_lat0 = cos(self._lat0)

    def project(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(north_m, east_m) of a point relative to the reference."""
        lat = radians(lat_deg)
        dlon = radians(lon_deg) - self._lon0
        sin_lat, cos_lat = sin(lat), cos(lat)
        cos_dlon = cos(dlon)
        arg = self._sin_lat0 * sin_lat + self._cos_lat0 * cos_lat * cos_dlon
        arg = 1.0 if arg > 1.0 else (-1.0 if arg < -1.0 else arg)
        c = acos(arg)
        k = c / sin(c) if c > 1e-12 else 1.0  # c/sin(c) -> 1; the bearing terms carry the precision
        north = k * (self._cos_lat0 * sin_lat - self._sin_lat0 * cos_lat * cos_dlon) * EARTH_RADIUS_M
        east = k * cos_lat * sin(dlon) * EARTH_RADIUS_M
        return north, east

    def reproject(self, north_m: float, east_m: float) -> tuple[float, float]:
        """(lat_deg, lon_deg) of a local point."""
        x = north_m / EARTH_RADIUS_M
        y = east_m / EARTH_RADIUS_M
        c = sqrt(x * x + y * y)
        if c < 1e-15:
            return self.lat0_deg, self.lon0_deg
        sin_c, cos_c = sin(c), cos(c)
        lat = asin(max(-1.0, min(1.0, cos_c * self._sin_lat0 + x * sin_c * self._cos_lat0 / c)))
        lon = self._lon0 + atan2(y * sin_c, c * self._cos_lat0 * cos_c - x * self._sin_lat0 * sin_c)
        lon_deg = degrees(lon)
        if not -180.0 <= lon_deg <= 180.0:  # across the antimeridian
            lon_deg = (lon_deg + 180.0) % 360.0 - 180.0
        return degrees(lat), lon_deg


class LocalFrame:
    """An estimate's local NED frame, anchored at the estimate's geodetic reference: lat/lon/alt <-> NED.

    Holds only a cached projection, rebuilt when the reference moves; the estimate is passed in.
    """

    __slots__ = ("_ref", "_proj")

    def __init__(self):
        self._ref = None
        self._proj = None

    def _projection(self, est) -> MapProjection:
        ref = (est.ref_lat_deg, est.ref_lon_deg)
        if self._ref != ref:
            self._proj = MapProjection(*ref)
            self._ref = ref
        return self._proj

    def to_local(self, est, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> tuple[float, float, float]:
        n, e = self._projection(est).project(lat_deg, lon_deg)
        return (n, e, est.ref_alt_amsl_m - alt_amsl_m)

    def to_global(self, est, ned) -> tuple[float, float, float]:
        lat, lon = self._projection(est).reproject(ned[0], ned[1])
        return (lat, lon, est.ref_alt_amsl_m - ned[2])
