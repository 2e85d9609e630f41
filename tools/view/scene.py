"""The scene: what is drawn, where, in which frame; one description for the snapshot and the viewer.

Items are plain geometry with a frame: "body" items (FRD, metres from the centre of gravity)
ride on the vehicle's pose, "world" items (NED, metres from the local origin) stay. Renderers
only draw them: the snapshot (snapshot.py) transforms body items with `to_world`, the viewer
(rerun_view.py) logs them under the vehicle's transform. Colours are RGB 0..255.

- body: one arm per rotor, the rotor discs (blue: counter-clockwise, orange: clockwise, seen
  from above, PX4's spins), the nose (red) and the body axes F (red), R (green), D (blue);
- world: the N, E, D axes at the local origin (red, green, blue; labelled), a scale bar of a
  round length on the ground, home, the mission items and the lines between them, geofences
  (inclusion green, exclusion red) and obstacles as walls, the whole path (grey);
- per instant: the vehicle at its pose, the position setpoint and the path flown so far.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .flight import Flight, quat_to_matrix

BLUE, ORANGE, RED, GREEN, DBLUE = (31, 119, 180), (255, 127, 14), (214, 39, 40), (44, 160, 44), (40, 60, 200)
GREY, MAGENTA, BLACK, PURPLE = (150, 150, 150), (200, 0, 200), (20, 20, 20), (120, 60, 160)


@dataclass(frozen=True)
class Lines:
    name: str
    strips: tuple  # of (k, 3) arrays
    color: tuple
    width_px: float = 1.5


@dataclass(frozen=True)
class Points:
    name: str
    positions: np.ndarray  # (k, 3)
    color: tuple
    radius_m: float = 0.1
    labels: tuple | None = None


@dataclass(frozen=True)
class Arrows:
    name: str
    origins: np.ndarray  # (k, 3)
    vectors: np.ndarray  # (k, 3)
    colors: tuple  # one per arrow
    labels: tuple | None = None


@dataclass(frozen=True)
class Scene:
    body: tuple  # items in body FRD
    world: tuple  # static items in world NED
    scale_m: float  # the scale bar's length
    bounds_ned_m: np.ndarray  # (2, 3): min, max of everything in the world
    vehicle_scale: float  # how much a view of the whole flight enlarges the vehicle to show it


def _circle(cx, cy, r, n=24, z=0.0) -> np.ndarray:
    a = np.linspace(0.0, 2 * math.pi, n + 1)
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a), np.full_like(a, z)], axis=1)


def body_items(flight: Flight) -> tuple:
    rotors = flight.rotors
    arm = max(math.hypot(r.x_m, r.y_m) for r in rotors)
    disc = 0.45 * arm if len(rotors) <= 4 else 0.3 * arm
    arms = tuple(np.array([[0.0, 0.0, 0.0], [r.x_m, r.y_m, 0.0]]) for r in rotors)
    ccw = tuple(_circle(r.x_m, r.y_m, disc) for r in rotors if r.spin > 0)
    cw = tuple(_circle(r.x_m, r.y_m, disc) for r in rotors if r.spin <= 0)
    axes_len = 1.6 * arm
    items = [Lines("arms", arms, BLACK, 3.0), Lines("nose", (np.array([[0.0, 0, 0], [1.3 * arm, 0, 0]]),), RED, 3.0),
             Arrows("axes", np.zeros((3, 3)), np.eye(3) * axes_len, (RED, GREEN, DBLUE), ("F", "R", "D"))]
    if ccw:
        items.append(Lines("rotors_ccw", ccw, BLUE, 2.0))
    if cw:
        items.append(Lines("rotors_cw", cw, ORANGE, 2.0))
    return tuple(items)


def _nice(x: float) -> float:
    """The largest 1, 2, 5 x 10^k not above x."""
    if x <= 0:
        return 1.0
    k = math.floor(math.log10(x))
    for m in (5, 2, 1):
        if m * 10 ** k <= x:
            return float(m * 10 ** k)
    return float(10 ** k)


def _bounds(flight: Flight) -> np.ndarray:
    pts = [np.zeros((1, 3))]
    for name in ("pos_ned_m", "pos_true_ned_m"):
        if flight.has(name):
            v = flight.series[name].values
            pts.append(v[np.all(np.isfinite(v), axis=1)])
    if flight.home_ned_m is not None:
        pts.append(np.array([flight.home_ned_m]))
    pts += [np.array([m.ned_m]) for m in flight.mission if m.ned_m is not None]
    for r in flight.regions:
        if r.polygon_ne_m is not None:
            pts.append(np.column_stack([r.polygon_ne_m, np.zeros(len(r.polygon_ne_m))]))
        elif r.center_ne_m is not None:
            c = np.array([*r.center_ne_m, 0.0])
            pts.append(np.array([c - [r.radius_m, r.radius_m, 0], c + [r.radius_m, r.radius_m, 0]]))
    allp = np.concatenate(pts)
    return np.array([allp.min(axis=0), allp.max(axis=0)])


def _region_lines(r, top_d_m: float) -> list:
    if r.polygon_ne_m is not None:
        ne = np.vstack([r.polygon_ne_m, r.polygon_ne_m[:1]])
    else:
        ring = _circle(r.center_ne_m[0], r.center_ne_m[1], r.radius_m, 48)
        ne = ring[:, :2]
    bottom = np.column_stack([ne, np.zeros(len(ne))])
    top = np.column_stack([ne, np.full(len(ne), top_d_m)])
    step = max(1, len(ne) // 8) if r.polygon_ne_m is None else 1
    posts = [np.array([bottom[i], top[i]]) for i in range(0, len(ne) - 1, step)]
    return [bottom, top, *posts]


def build(flight: Flight) -> Scene:
    bounds = _bounds(flight)
    span = float(max(np.max(bounds[1, :2] - bounds[0, :2]), bounds[1, 2] - bounds[0, 2], 2.0))
    scale = _nice(span / 4.0)
    ground_d = max(0.0, float(bounds[1, 2]))
    world = [Arrows("frame", np.zeros((3, 3)), np.eye(3) * scale, (RED, GREEN, DBLUE), ("N", "E", "D"))]
    n0, e0 = bounds[0, 0] - 0.1 * span, bounds[0, 1]
    world.append(Lines("scale", (np.array([[n0, e0, ground_d], [n0, e0 + scale, ground_d]]),), BLACK, 4.0))
    world.append(Points("scale_label", np.array([[n0, e0 + scale / 2, ground_d]]), BLACK, 0.0, (f"{scale:g} m",)))
    if flight.home_ned_m is not None:
        world.append(Points("home", np.array([flight.home_ned_m], dtype=float), GREEN, 0.25, ("H",)))
    placed = [m for m in flight.mission if m.ned_m is not None]
    if placed:
        pos = np.array([m.ned_m for m in placed], dtype=float)
        world.append(Lines("mission_lines", (pos,), PURPLE, 1.5))
        world.append(Points("mission", pos, PURPLE, 0.2, tuple(m.label for m in placed)))
    top = float(bounds[0, 2]) - 2.0
    for kind, color in (("fence-inclusion", GREEN), ("fence-exclusion", RED), ("obstacle", BLACK)):
        strips = [s for r in flight.regions if r.kind == kind for s in _region_lines(r, min(top, r.top_d_m))]
        if strips:
            world.append(Lines(kind, tuple(strips), color, 1.5))
    if flight.has("pos_ned_m"):
        p = flight.series["pos_ned_m"].values
        world.append(Lines("path", (p[::5] if len(p) > 10 else p,), GREY, 1.0))
    arm = max(math.hypot(r.x_m, r.y_m) for r in flight.rotors)
    vehicle_scale = float(max(1.0, round(0.06 * span / arm)))
    return Scene(body=body_items(flight), world=tuple(world), scale_m=scale, bounds_ned_m=bounds,
                 vehicle_scale=vehicle_scale)


def to_world(item, pos_ned_m, q_wxyz, scale: float = 1.0):
    """A body item placed at a pose (enlarged `scale` times): the same item in world NED."""
    rot = quat_to_matrix(q_wxyz) * scale
    pos = np.asarray(pos_ned_m, dtype=float)
    if isinstance(item, Lines):
        return Lines(item.name, tuple(s @ rot.T + pos for s in item.strips), item.color, item.width_px)
    if isinstance(item, Points):
        return Points(item.name, item.positions @ rot.T + pos, item.color, item.radius_m, item.labels)
    return Arrows(item.name, item.origins @ rot.T + pos, item.vectors @ rot.T, item.colors, item.labels)


def instant(flight: Flight, t_s: float, vehicle_scale: float = 1.0) -> tuple:
    """World items of one instant: the vehicle's body at its pose, the setpoint, the path so far."""
    pos, q = flight.pose_at(t_s)
    items = []
    trail = flight.series["pos_ned_m"].until(t_s).values
    if len(trail) > 1:
        items.append(Lines("trail", (trail,), BLUE, 2.0))
    sp = flight.value_at("pos_sp_ned_m", t_s)
    if sp is not None and np.all(np.isfinite(sp)):
        items.append(Points("setpoint", np.array([sp], dtype=float), MAGENTA, 0.15, ("sp",)))
    items += [to_world(i, pos, q, vehicle_scale) for i in body_items(flight)]  # last: drawn on top
    return tuple(items)
