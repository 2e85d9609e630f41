"""PX4's collision prevention in position mode: the pilot's velocity setpoint limited near obstacles.

As PX4's CollisionPrevention (lib/collision_prevention) in velocity form: the range sensor's sectors
(topics.ObstacleDistance, body FRD) go into a map of 72 bins of 5 degrees, each with the time and
the maximum range of its data; a bin older than 0.5 s is unknown again. With CP_DIST > 0 and the
sticks deflected:
- the setpoint's direction may turn by up to CP_GUIDE_ANG (whole bins) towards the bin with the most
  free space (a three-bin moving average, with a cost for turning away from the command);
- every bin within 90 degrees of the (turned) direction that sees an obstacle inside its range limits
  the speed along it: the distance to keep is max(CP_DIST, the sensor's minimum), the distance flown
  in CP_DELAY at the current speed towards it is taken off, and what remains is the braking distance
  of both the position loop (MPC_XY_P * d) and a jerk-limited stop (MPC_JERK_MAX, MPC_ACC_HOR); the
  bin's limit is that speed divided by the bin's projection on the direction;
- a direction without data stops the vehicle unless CP_GO_NO_DATA allows it outside the sensor's
  field of view; without any fresh data the vehicle does not move.
"""

from __future__ import annotations

import math

BIN_DEG = 5.0
BINS = 72
UNKNOWN = 65535
STALE_US = 500_000  # PX4 RANGE_STREAM_TIMEOUT_US


def max_speed_from_distance(jerk: float, accel: float, distance: float, final_speed: float = 0.0) -> float:
    """The highest speed from which a jerk- and acceleration-limited stop ends within `distance`
    (PX4 math::trajectory::computeMaxSpeedFromDistance)."""
    b = 4.0 * accel * accel / jerk
    c = -2.0 * accel * distance - final_speed * final_speed
    return max(0.0, 0.5 * (-b + math.sqrt(b * b - 4.0 * c)))


class CollisionPrevention:
    __slots__ = ("distances", "stamps", "max_ranges", "fov", "min_distance_cm", "map_stamp", "last_source_us",
                 "limited")

    def __init__(self):
        self.distances = [UNKNOWN] * BINS
        self.stamps = [-1] * BINS
        self.max_ranges = [0] * BINS
        self.fov = [False] * BINS
        self.min_distance_cm = UNKNOWN
        self.map_stamp = -1
        self.last_source_us = -1
        self.limited = False  # the last setpoint was changed

    # -- the map -------------------------------------------------------------------------------
    def _enter(self, i: int, range_cm: int, reading_cm: int) -> bool:
        """PX4's rule for replacing a bin's data with this sensor's."""
        d, mr = self.distances[i], self.max_ranges[i]
        if reading_cm < range_cm:
            return (d < mr and range_cm <= mr) or d >= mr
        return (d >= mr and range_cm >= mr) or (d < mr and range_cm == mr)

    def update_map(self, od, now_us: int) -> None:
        if od.valid and od.time_us != self.last_source_us and od.increment_deg > 0 and now_us - od.time_us < STALE_US:
            self.last_source_us = od.time_us
            self.map_stamp = max(self.map_stamp, od.time_us)
            self.min_distance_cm = min(self.min_distance_cm, od.min_distance_cm)
            n = min(BINS, int(360.0 / od.increment_deg))
            for j in range(n):
                dj = od.distances_cm[j]
                if dj == UNKNOWN:
                    continue
                lo = od.angle_offset_deg + (j - 0.5) * od.increment_deg
                hi = lo + od.increment_deg
                for i in _bins_between(lo, hi):
                    if self._enter(i, od.max_distance_cm, dj):
                        self.distances[i] = dj
                        self.stamps[i] = od.time_us
                        self.max_ranges[i] = od.max_distance_cm
                        self.fov[i] = True
        for i in range(BINS):
            if self.stamps[i] >= 0 and now_us - self.stamps[i] > STALE_US:
                self.distances[i] = UNKNOWN

    def data_present(self, now_us: int) -> bool:
        return now_us - self.map_stamp < STALE_US and any(d != UNKNOWN for d in self.distances)

    # -- the setpoint --------------------------------------------------------------------------
    def _adapt_direction(self, sp_index: int, cp_dist: float, guide_deg: float) -> int:
        guidance = int(guide_deg // BIN_DEG)
        best, new = 9999.0, sp_index
        for i in range(sp_index - guidance, sp_index + guidance + 1):
            mean = 0.0
            for j in (i - 1, i, i + 1):
                d = self.distances[j % BINS]
                mean += cp_dist * 100.0 if d == UNKNOWN else d
            mean /= 3.0
            b = i % BINS
            cost = cp_dist * 50.0 * abs(i - sp_index) - mean - self.distances[b]
            if cost < best and self.distances[b] != UNKNOWN:
                best, new = cost, b
        return new

    def limit(self, vel_sp, vel, yaw: float, now_us: int, params) -> tuple[float, float]:
        """The horizontal velocity setpoint (north, east) as collision prevention lets it be."""
        self.limited = False
        cp_dist = params["CP_DIST"]
        if cp_dist <= 0.0:
            return vel_sp
        vn, ve = vel_sp
        length = math.hypot(vn, ve)
        if not self.data_present(now_us):
            self.limited = length > 0.0
            return 0.0, 0.0
        if length <= 0.001:
            return vel_sp
        keep = max(self.min_distance_cm / 100.0, cp_dist)
        body_deg = (math.degrees(math.atan2(ve, vn) - yaw)) % 360.0
        index = int(body_deg // BIN_DEG) % BINS
        dn, de = vn / length, ve / length
        new = self._adapt_direction(index, cp_dist, params["CP_GUIDE_ANG"])
        if new != index:
            a = yaw + math.radians(new * BIN_DEG)
            dn, de, index = math.cos(a), math.sin(a), new
        vmax = length
        xy_p, jerk, acc = params["MPC_XY_P"], params["MPC_JERK_MAX"], params["MPC_ACC_HOR"]
        delay = params["CP_DELAY"]
        for i in range(BINS):
            d_cm = self.distances[i]
            if d_cm == UNKNOWN:
                if i == index and (not params["CP_GO_NO_DATA"] or self.fov[i]):
                    vmax = 0.0
                continue
            a = yaw + math.radians(i * BIN_DEG)
            bn, be = math.cos(a), math.sin(a)
            projection = bn * dn + be * de
            if projection <= 0.0 or d_cm >= self.max_ranges[i]:
                continue
            v_along = max(0.0, vel[0] * bn + vel[1] * be)
            stop = max(0.0, d_cm * 0.01 - keep - v_along * delay)
            v_bin = min(xy_p * stop, max_speed_from_distance(jerk, acc, stop))
            if projection > 0.01:
                v_bin /= projection
            else:
                continue
            vmax = min(vmax, v_bin)
        out = (dn * vmax, de * vmax)
        self.limited = vmax < length or new != int(body_deg // BIN_DEG) % BINS
        return out


_SPANS: dict = {}


def _bins_between(lo_deg: float, hi_deg: float):
    """The map bins (centred at i * 5 deg, FRD from the nose) whose span overlaps (lo, hi)."""
    key = (lo_deg, hi_deg)
    hit = _SPANS.get(key)
    if hit is not None:
        return hit
    out = []
    for i in range(BINS):
        blo = (i - 0.5) * BIN_DEG
        for shift in (-360.0, 0.0, 360.0):
            a, b = blo + shift, blo + BIN_DEG + shift
            if lo_deg < b and hi_deg > a:
                out.append(i)
                break
    if len(_SPANS) < 4096:
        _SPANS[key] = out
    return out
