"""Seed 002's navigation: a detector finds the obstacles in the range image, takes each one's centre and
radius, and the planner picks boundary points around them on the way to a goal.

Pure functions and small classes, used by the scenario runner (`avoid` events, MIL and PIL alike) and by
the companion program examples/native/avoidance.py (mavsdk offboard):

    scan = scan_from_obstacle_distance(msg)          # OBSTACLE_DISTANCE as a client receives it
    found = GeometricDetector().detect(scan, Pose(n, e, yaw))
    path = plan_path((n, e), goal_ne, found, clearance_m=1.0)
    follow = PathFollower((n, e), path, speed_m_s=1.0)  # follow(t_s) -> ((n, e), (vn, ve), done)

A run replans on the way (`merge` keeps what was seen before): an obstacle hidden behind the first
one is found once the vehicle is past it; a new plan starts only on a leg towards the goal, never
in the middle of a detour.

The detector interface (`Detector.detect(scan, pose) -> [Detection]`) is what the learned detector
(tools/detector/, seed 002 uses a CNN) implements too; `fcuemu.tools.detector.DETECTORS` names them.
The geometric one models each obstacle as a cylinder: a run of
adjacent sectors that see something, its nearest range d and its angular width 2a give the radius
r = d sin a / (1 - sin a) and the centre at d + r along the run's middle bearing. A run seen only in part
(next to a nearer one that hides the rest, or at the edge of a limited field of view) is left for a
later look.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Protocol

UNKNOWN_CM = 65535


class Pose(NamedTuple):
    north_m: float
    east_m: float
    yaw_rad: float


class RangeScan(NamedTuple):
    """A range image: per sector its bearing from the nose (rad, FRD: right positive) and range (m;
    inf = nothing within max_range_m)."""
    angles_rad: tuple
    ranges_m: tuple
    increment_rad: float
    max_range_m: float


@dataclass(frozen=True)
class Detection:
    north_m: float
    east_m: float
    radius_m: float
    range_m: float = math.nan  # from the vehicle to the nearest point seen


def scan_from_obstacle_distance(m) -> RangeScan:
    """A RangeScan from an OBSTACLE_DISTANCE message (pymavlink's, or any object with its fields):
    sectors with UINT16_MAX are left out, max_distance + 1 (or more) is nothing in range."""
    inc = m.increment_f if m.increment_f > 0 else float(m.increment)
    angles, ranges = [], []
    for i, d in enumerate(m.distances):
        if d == UNKNOWN_CM:
            continue
        angles.append(math.radians(m.angle_offset + i * inc))
        ranges.append(math.inf if d > m.max_distance else d * 0.01)
    return RangeScan(tuple(angles), tuple(ranges), math.radians(inc), m.max_distance * 0.01)


class Detector(Protocol):
    def detect(self, scan: RangeScan, pose: Pose) -> list[Detection]:
        """The obstacles in the scan, in the world frame (north, east, radius)."""


class GeometricDetector:
    """Obstacles as runs of adjacent hit sectors (a range jump of more than `jump_m` starts a new one)."""

    def __init__(self, jump_m: float = 1.0):
        self.jump_m = jump_m

    def detect(self, scan: RangeScan, pose: Pose) -> list[Detection]:
        n = len(scan.ranges_m)
        if n == 0:
            return []
        hits = [math.isfinite(r) for r in scan.ranges_m]
        full_ring = abs(n * scan.increment_rad - 2 * math.pi) < 1e-6
        runs, cur = [], []
        for i in range(n):
            if hits[i] and cur and abs(scan.ranges_m[i] - scan.ranges_m[cur[-1]]) <= self.jump_m:
                cur.append(i)
            elif hits[i]:
                if cur:
                    runs.append(cur)
                cur = [i]
            elif cur:
                runs.append(cur)
                cur = []
        if cur:
            runs.append(cur)
        if full_ring and len(runs) > 1 and runs[0][0] == 0 and runs[-1][-1] == n - 1 \
                and abs(scan.ranges_m[0] - scan.ranges_m[n - 1]) <= self.jump_m:
            runs[0] = runs.pop() + runs[0]  # the run across the nose
        out = []
        for run in runs:
            d = min(scan.ranges_m[i] for i in run)
            if self._partial(scan, run, full_ring):
                continue  # seen in part only (behind a nearer one, or cut by the field of view): later
            # the run's angular width: its k sectors' centre rays hit, the next ones' miss, so the edges lie
            # between (k - 1) and (k + 1) increments apart: take the middle, k increments
            half = 0.5 * len(run) * scan.increment_rad
            s = min(math.sin(min(half, 0.5 * math.pi - 1e-3)), 0.95)
            r = d * s / (1.0 - s)
            first, last = scan.angles_rad[run[0]], scan.angles_rad[run[-1]]
            span = (last - first) % (2 * math.pi)
            bearing = pose.yaw_rad + first + 0.5 * span
            c = d + r
            out.append(Detection(pose.north_m + c * math.cos(bearing), pose.east_m + c * math.sin(bearing), r, d))
        return out


    def _partial(self, scan: RangeScan, run: list, full_ring: bool) -> bool:
        n = len(scan.ranges_m)
        if len(run) >= n:
            return False
        d = min(scan.ranges_m[i] for i in run)
        for k in (run[0] - 1, run[-1] + 1):
            if not full_ring and not 0 <= k < n:
                return True  # at the edge of the sensor's view
            r = scan.ranges_m[k % n]
            if math.isfinite(r) and r < d - self.jump_m:
                return True  # a nearer obstacle hides the rest
        return False





def plan_path(start_ne, goal_ne, detections, clearance_m: float = 1.0, max_detours: int = 8) -> list:
    """Waypoints (north, east) from start to goal: each obstacle whose circle, grown by clearance_m, the
    straight line crosses is passed by two boundary points on its far side from the line (the corners
    of the square around the grown circle, so the legs never cut it); start not included, goal last."""
    path, here = [], (float(start_ne[0]), float(start_ne[1]))
    goal = (float(goal_ne[0]), float(goal_ne[1]))
    passed = set()
    for _ in range(max_detours):
        hit = _first_crossed(here, goal, detections, clearance_m, passed)
        if hit is None:
            break
        k, det = hit
        passed.add(k)
        dn, de = goal[0] - here[0], goal[1] - here[1]
        length = math.hypot(dn, de)
        un, ue = dn / length, de / length
        side = un * (det.east_m - here[1]) - ue * (det.north_m - here[0])  # > 0: centre right of the line
        nn, ne = (ue, -un) if side >= 0.0 else (-ue, un)  # to the left of the line if the centre is right
        R = det.radius_m + clearance_m
        a = (det.north_m - un * R + nn * R, det.east_m - ue * R + ne * R)
        b = (det.north_m + un * R + nn * R, det.east_m + ue * R + ne * R)
        path += [a, b]
        here = b
    path.append(goal)
    return path


def _first_crossed(a, b, detections, clearance_m, passed):
    best = None
    for k, d in enumerate(detections):
        if k in passed:
            continue
        t, dist = _segment_distance(a, b, (d.north_m, d.east_m))
        if dist < d.radius_m + clearance_m and (best is None or t < best[0]):
            best = (t, k, d)
    return None if best is None else (best[1], best[2])


def _segment_distance(a, b, p):
    """(where along a-b the nearest point lies, 0..1; the distance from p to the segment)."""
    dn, de = b[0] - a[0], b[1] - a[1]
    L2 = dn * dn + de * de
    t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * dn + (p[1] - a[1]) * de) / L2))
    return t, math.hypot(a[0] + t * dn - p[0], a[1] + t * de - p[1])


def path_clearance_m(start_ne, path, detections) -> float:
    """The least distance from the planned legs to the detected circles (negative: a leg cuts one)."""
    pts = [tuple(start_ne)] + list(path)
    return min((_segment_distance(pts[i], pts[i + 1], (d.north_m, d.east_m))[1] - d.radius_m
                for i in range(len(pts) - 1) for d in detections), default=math.inf)


def merge(known: list, found: list) -> list:
    """The obstacles known so far updated with a new view: a detection overlapping a known one replaces
    it (a nearer view measures better), the others are added."""
    out = list(known)
    for d in found:
        for i, k in enumerate(out):
            if math.hypot(d.north_m - k.north_m, d.east_m - k.east_m) < d.radius_m + k.radius_m:
                out[i] = d
                break
        else:
            out.append(d)
    return out


class PathFollower:
    """A point moving along the polyline at speed_m_s: `(t_s) -> ((north, east), (vn, ve), done)`;
    the vehicle flies it as position setpoints with the velocity as feed-forward."""

    def __init__(self, start_ne, path, speed_m_s: float = 1.0):
        self.pts = [tuple(map(float, start_ne))] + [tuple(map(float, p)) for p in path]
        self.speed = float(speed_m_s)
        self.legs = []
        for i in range(len(self.pts) - 1):
            (a0, a1), (b0, b1) = self.pts[i], self.pts[i + 1]
            self.legs.append(math.hypot(b0 - a0, b1 - a1))
        self.length_m = sum(self.legs)

    def on_last_leg(self, t_s: float) -> bool:
        """On the leg that ends at the goal (no detour in progress): where a new plan may start."""
        return max(0.0, t_s) * self.speed >= self.length_m - (self.legs[-1] if self.legs else 0.0)

    def __call__(self, t_s: float):
        s = max(0.0, t_s) * self.speed
        for i, L in enumerate(self.legs):
            if s <= L and L > 0:
                (a0, a1), (b0, b1) = self.pts[i], self.pts[i + 1]
                f = s / L
                un, ue = (b0 - a0) / L, (b1 - a1) / L
                return (a0 + f * (b0 - a0), a1 + f * (b1 - a1)), (un * self.speed, ue * self.speed), False
            s -= L
        return self.pts[-1], (0.0, 0.0), True
