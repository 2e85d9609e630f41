"""The world around the vehicle: obstacles standing on the ground plane, and the range sensor that sees them.

A world is a JSON / TOML document (the sim's `--world FILE` or `--world JSON`, a scenario's
`[[obstacles]]` and `[range_sensor]`):

    {"obstacles": [
        {"type": "cylinder", "center_ne_m": [10, 0], "radius_m": 1.0, "height_m": 8.0},
        {"type": "box", "center_ne_m": [20, 3], "size_m": [2, 4, 6], "yaw_deg": 30}],
     "range_sensor": {"rate_hz": 10, "fov_deg": 360, "sectors": 72, "max_range_m": 20,
                      "min_range_m": 0.2, "noise_std_m": 0.02}}

Obstacles stand on the ground (z = 0) up to their height; a box's size is length along its own
x (north at yaw 0), width, height, turned by yaw about down. `World.distance_m(pos)` is the signed
distance from a point to the nearest obstacle surface (negative inside); the vehicle collides when
a sphere of its arm radius touches one. `World.ray_m` casts a horizontal ray. The range sensor
(a rangefinder ring, or a forward depth sensor with fov < 360) casts one ray per sector, centred,
in the body's heading (level: the sectors are horizontal whatever the roll and pitch), as PX4's
OBSTACLE_DISTANCE describes: sector i looks at angle_offset + i * increment from the nose.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

from fcuemu.iolib import schema as s

OBSTACLE_TYPES = ("cylinder", "box")
MAX_SECTORS = 72  # OBSTACLE_DISTANCE carries 72 distances

_POS = s.Num(0, lo_open=True)
CYLINDER = s.Table({"type": s.Str(OBSTACLE_TYPES), "center_ne_m": s.Vec(2), "radius_m": s.Num(0, 1000, lo_open=True),
                    "height_m": s.Num(0, 10_000, lo_open=True), "name": s.Str()},
                   required=("type", "center_ne_m", "radius_m", "height_m"))
BOX = s.Table({"type": s.Str(OBSTACLE_TYPES), "center_ne_m": s.Vec(2),
               "size_m": s.Vec(3, s.Num(0, 10_000, lo_open=True)), "yaw_deg": s.Num(-360, 360), "name": s.Str()},
              required=("type", "center_ne_m", "size_m"))
OBSTACLE = s.Tagged("type", {"cylinder": CYLINDER, "box": BOX})
RANGE_SENSOR = s.Table({"rate_hz": s.Num(0, 250, lo_open=True), "fov_deg": s.Num(0, 360, lo_open=True),
                        "sectors": s.Num(1, MAX_SECTORS, integer=True), "max_range_m": s.Num(0, 600, lo_open=True),
                        "min_range_m": s.Num(0, 600), "noise_std_m": s.Num(0, 10)})
WORLD = s.Table({"obstacles": s.List(OBSTACLE), "range_sensor": RANGE_SENSOR})


class WorldError(s.SchemaError):
    pass


@dataclass(frozen=True)
class Cylinder:
    north_m: float
    east_m: float
    radius_m: float
    height_m: float
    name: str = ""

    def distance_m(self, n: float, e: float, alt: float) -> float:
        """Signed distance from (north, east, altitude) to the surface (negative inside)."""
        qx = math.hypot(n - self.north_m, e - self.east_m) - self.radius_m
        h2 = 0.5 * self.height_m
        qz = abs(alt - h2) - h2
        return _sdf2(qx, qz)

    def ray_m(self, n: float, e: float, alt: float, dn: float, de: float) -> float:
        """Distance along the horizontal unit ray (dn, de) to the side wall; inf if it misses."""
        if not 0.0 <= alt <= self.height_m:
            return math.inf
        px, py = n - self.north_m, e - self.east_m
        b = px * dn + py * de
        c = px * px + py * py - self.radius_m * self.radius_m
        if c <= 0.0:
            return 0.0
        disc = b * b - c
        if disc < 0.0 or b > 0.0:
            return math.inf
        return -b - math.sqrt(disc)


@dataclass(frozen=True)
class Box:
    north_m: float
    east_m: float
    length_m: float
    width_m: float
    height_m: float
    yaw_rad: float = 0.0
    name: str = ""

    def _local(self, n: float, e: float) -> tuple[float, float]:
        c, s_ = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        dn, de = n - self.north_m, e - self.east_m
        return c * dn + s_ * de, -s_ * dn + c * de

    def distance_m(self, n: float, e: float, alt: float) -> float:
        x, y = self._local(n, e)
        qx, qy = abs(x) - 0.5 * self.length_m, abs(y) - 0.5 * self.width_m
        h2 = 0.5 * self.height_m
        qz = abs(alt - h2) - h2
        out = math.sqrt(max(qx, 0.0) ** 2 + max(qy, 0.0) ** 2 + max(qz, 0.0) ** 2)
        return out + min(max(qx, qy, qz), 0.0)

    def ray_m(self, n: float, e: float, alt: float, dn: float, de: float) -> float:
        if not 0.0 <= alt <= self.height_m:
            return math.inf
        x, y = self._local(n, e)
        c, s_ = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        ux, uy = c * dn + s_ * de, -s_ * dn + c * de
        t0, t1 = -math.inf, math.inf
        for p, u, half in ((x, ux, 0.5 * self.length_m), (y, uy, 0.5 * self.width_m)):
            if abs(u) < 1e-12:
                if abs(p) > half:
                    return math.inf
                continue
            a, b = (-half - p) / u, (half - p) / u
            if a > b:
                a, b = b, a
            t0, t1 = max(t0, a), min(t1, b)
        if t0 > t1 or t1 < 0.0:
            return math.inf
        return max(t0, 0.0)


def _sdf2(qx: float, qz: float) -> float:
    return math.hypot(max(qx, 0.0), max(qz, 0.0)) + min(max(qx, qz), 0.0)


@dataclass(frozen=True)
class RangeSensor:
    """A ring of `sectors` rays over `fov_deg` centred on the nose (360: all round)."""
    rate_hz: float = 10.0
    fov_deg: float = 360.0
    sectors: int = 72
    max_range_m: float = 20.0
    min_range_m: float = 0.2
    noise_std_m: float = 0.0

    @property
    def increment_deg(self) -> float:
        return self.fov_deg / self.sectors

    @property
    def angle_offset_deg(self) -> float:
        """The first sector's centre, from the nose (FRD: positive to the right)."""
        return 0.0 if self.fov_deg >= 360.0 else -0.5 * self.fov_deg + 0.5 * self.increment_deg

    def sector_angles_rad(self) -> list[float]:
        return [math.radians(self.angle_offset_deg + i * self.increment_deg) for i in range(self.sectors)]


@dataclass(frozen=True)
class World:
    obstacles: tuple = ()
    range_sensor: RangeSensor | None = None

    def __bool__(self) -> bool:
        return bool(self.obstacles) or self.range_sensor is not None

    def distance_m(self, n: float, e: float, alt: float) -> float:
        """Signed distance to the nearest obstacle surface; inf without obstacles."""
        return min((o.distance_m(n, e, alt) for o in self.obstacles), default=math.inf)

    def nearest(self, n: float, e: float, alt: float):
        """(distance, index) of the nearest obstacle; (inf, -1) without obstacles."""
        best, k = math.inf, -1
        for i, o in enumerate(self.obstacles):
            d = o.distance_m(n, e, alt)
            if d < best:
                best, k = d, i
        return best, k

    def ray_m(self, n: float, e: float, alt: float, heading_rad: float) -> float:
        dn, de = math.cos(heading_rad), math.sin(heading_rad)
        return min((o.ray_m(n, e, alt, dn, de) for o in self.obstacles), default=math.inf)

    def to_doc(self) -> dict:
        """The world as a document `parse_world` reads back (the sim's --world JSON)."""
        obs = []
        for o in self.obstacles:
            if isinstance(o, Cylinder):
                d = {"type": "cylinder", "center_ne_m": [o.north_m, o.east_m], "radius_m": o.radius_m,
                     "height_m": o.height_m}
            else:
                d = {"type": "box", "center_ne_m": [o.north_m, o.east_m], "size_m": [o.length_m, o.width_m, o.height_m],
                     "yaw_deg": math.degrees(o.yaw_rad)}
            if o.name:
                d["name"] = o.name
            obs.append(d)
        doc = {"obstacles": obs}
        if self.range_sensor is not None:
            r = self.range_sensor
            doc["range_sensor"] = {"rate_hz": r.rate_hz, "fov_deg": r.fov_deg, "sectors": r.sectors,
                                   "max_range_m": r.max_range_m, "min_range_m": r.min_range_m,
                                   "noise_std_m": r.noise_std_m}
        return doc

    def describe(self, i: int) -> str:
        o = self.obstacles[i]
        kind = "cylinder" if isinstance(o, Cylinder) else "box"
        return f"obstacle {i} ({kind})"  # short: a STATUSTEXT holds 50 characters


def parse_world(doc: dict, where: str = "world", prefix: str = "") -> World:
    """A World from its document, checked first (WorldError names the key: `obstacles[1].radius_m: ...`).
    `prefix` is put before the key paths (a scenario's keys are at its top level)."""
    def fail(path: str, message: str):
        raise WorldError(f"{where}: {prefix}{path}: {message}" if path else f"{where}: {message}")

    doc = WORLD.check(doc, "", fail)
    obstacles = []
    for i, o in enumerate(doc.get("obstacles", [])):
        n, e = (float(v) for v in o["center_ne_m"])
        if o["type"] == "cylinder":
            obstacles.append(Cylinder(n, e, float(o["radius_m"]), float(o["height_m"]), o.get("name", "")))
        else:
            length, width, height = (float(v) for v in o["size_m"])
            obstacles.append(Box(n, e, length, width, height, math.radians(float(o.get("yaw_deg", 0.0))),
                                 o.get("name", "")))
    rs = None
    if "range_sensor" in doc:
        r = doc["range_sensor"]
        rs = RangeSensor(**{k: (int(v) if k == "sectors" else float(v)) for k, v in r.items()})
        if rs.min_range_m >= rs.max_range_m:
            fail("range_sensor.min_range_m", f"must be below max_range_m ({rs.min_range_m:g} >= {rs.max_range_m:g})")
    return World(tuple(obstacles), rs)


def load_world(arg: str) -> World:
    """The sim's --world: a JSON document inline (starts with '{') or a .json / .toml file."""
    text = arg.strip()
    if text.startswith("{"):
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as e:
            raise WorldError(f"--world: not valid JSON: {e}") from None
        return parse_world(doc, "--world")
    try:
        with open(arg, "rb") as f:
            data = f.read()
    except OSError as e:
        raise WorldError(f"--world {arg}: cannot read: {e.strerror or e}") from None
    try:
        if arg.endswith(".toml"):
            import tomllib

            doc = tomllib.loads(data.decode())
        else:
            doc = json.loads(data)
    except (ValueError, UnicodeDecodeError) as e:
        raise WorldError(f"--world {arg}: not valid {'TOML' if arg.endswith('.toml') else 'JSON'}: {e}") from None
    return parse_world(doc, f"--world {arg}")
