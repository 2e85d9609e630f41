"""The geofence monitor (PX4's Geofence + Navigator::geofence_breach_check). Pure: no I/O, no clock.

Checked every CHECK_INTERVAL_US of vehicle time while GF_ACTION is not 0 and a position is
known, against three limits, each as PX4 tests them:
- GF_MAX_HOR_DIST: horizontal distance from home (0: off);
- GF_MAX_VER_DIST: altitude above home (0: off);
- the uploaded fence: inside every inclusion polygon / circle and outside every exclusion one.
The position is the estimate's (GF_SOURCE 0) or the GPS's (1). With GF_PREDICT 1 the point
tested is where the vehicle would stop: the braking distance v^2 / (2 MPC_ACC_HOR) ahead along
its horizontal velocity, and v^2 / (2 MPC_ACC_UP_MAX) above it while climbing.

Shapes are tested in the estimate's local NED frame (the fence's latitude / longitude projected
about the estimate's origin): a polygon by the even-odd rule (PNPOLY), a circle by its radius.
"""

from __future__ import annotations

import math

from ..mission.fence import Circle
from ..topics import GeofenceStatus

CHECK_INTERVAL_US = 200_000  # PX4 GEOFENCE_CHECK_INTERVAL_US


def inside_polygon(x: float, y: float, vertices) -> bool:
    """Even-odd rule: is (x, y) inside the polygon (vertices as (x, y))?"""
    inside = False
    n = len(vertices)
    for i in range(n):
        xi, yi = vertices[i]
        xj, yj = vertices[i - 1]
        if (yi >= y) != (yj >= y) and x <= (xj - xi) * (y - yi) / (yj - yi) + xi:
            inside = not inside
    return inside


class GeofenceMonitor:
    def __init__(self, fence, params, frame):
        self.fence = fence  # fcu/mission/fence.py FenceStore
        self.params = params
        self.frame = frame  # fcu/estimator/geo.py LocalFrame
        self._cache_key = None
        self._cache_shapes = None
        self._local_shapes = ()
        self._next_check_us = 0

    def configured(self) -> bool:
        p = self.params
        return bool(self.fence.shapes) or p["GF_MAX_HOR_DIST"] > 0 or p["GF_MAX_VER_DIST"] > 0

    def due(self, t_us: int) -> bool:
        if t_us < self._next_check_us:
            return False
        self._next_check_us = t_us + CHECK_INTERVAL_US
        return True

    # -- geometry ------------------------------------------------------------------------------
    def _shapes_local(self, est):
        """The fence's shapes in the estimate's local frame: ("poly", inclusion, [(n, e)]) / ("circle", ...)."""
        shapes = self.fence.shapes
        key = (est.ref_lat_deg, est.ref_lon_deg)
        if key != self._cache_key or shapes is not self._cache_shapes:
            self._cache_shapes = shapes
            out = []
            for s in shapes:
                if isinstance(s, Circle):
                    n, e, _ = self.frame.to_local(est, s.lat_deg, s.lon_deg, 0.0)
                    out.append(("circle", s.inclusion, (n, e), s.radius_m))
                else:
                    verts = [self.frame.to_local(est, lat, lon, 0.0)[:2] for lat, lon in s.vertices]
                    out.append(("poly", s.inclusion, verts, 0.0))
            self._cache_key, self._local_shapes = key, tuple(out)
        return self._local_shapes

    def inside_shapes(self, est, n: float, e: float, shapes=None) -> bool:
        for kind, inclusion, geo, radius in (self._shapes_local(est) if shapes is None else shapes):
            if kind == "circle":
                inside = (n - geo[0]) ** 2 + (e - geo[1]) ** 2 < radius * radius
            else:
                inside = inside_polygon(n, e, geo)
            if inside != inclusion:
                return False
        return True

    def shape_contains(self, est, shape_index: int, n: float, e: float) -> bool:
        return self.inside_shapes(est, n, e, (self._shapes_local(est)[shape_index],))

    # -- the check ------------------------------------------------------------------------------
    def position(self, est, gps):
        """(north, east, alt_amsl) of the vehicle in the estimate's frame, or None when unknown."""
        if self.params["GF_SOURCE"] == 1:
            if gps is None or gps.fix_type < 3 or not est.global_valid:
                return None
            n, e, _ = self.frame.to_local(est, gps.lat_deg, gps.lon_deg, 0.0)
            return n, e, gps.alt_amsl_m
        if not est.global_valid:
            return None
        n, e, d = est.pos_ned_m
        return n, e, est.ref_alt_amsl_m - d

    def check(self, t_us: int, est, gps, home, last: GeofenceStatus) -> GeofenceStatus:
        """This check's result; `last` carries the breach count and start."""
        p = self.params
        action = int(p["GF_ACTION"])
        configured = self.configured()
        pos = self.position(est, gps) if configured and action != 0 else None
        if pos is None:
            return GeofenceStatus(t_us, configured, action, False, False, False, False, last.breach_count,
                                  last.breach_time_us)
        n, e, alt = pos
        if p["GF_PREDICT"]:
            vn, ve, vd = est.vel_ned_m_s
            v = math.hypot(vn, ve)
            if v > 1e-3:
                d = v * v / (2.0 * p["MPC_ACC_HOR"])
                n, e = n + vn / v * d, e + ve / v * d
            if vd < 0:
                alt += vd * vd / (2.0 * p["MPC_ACC_UP_MAX"])
        max_dist = max_alt = False
        if home.valid:
            hn, he, _ = home.pos_ned_m
            max_dist = p["GF_MAX_HOR_DIST"] > 0 and math.hypot(n - hn, e - he) >= p["GF_MAX_HOR_DIST"]
            max_alt = p["GF_MAX_VER_DIST"] > 0 and alt - home.alt_amsl_m >= p["GF_MAX_VER_DIST"]
        custom = bool(self.fence.shapes) and not self.inside_shapes(est, n, e)
        breached = max_dist or max_alt or custom
        count, since = last.breach_count, last.breach_time_us
        if breached and not last.breached:
            count, since = count + 1, t_us
        return GeofenceStatus(t_us, configured, action, breached, max_dist, max_alt, custom, count, since)
