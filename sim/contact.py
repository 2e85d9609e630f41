"""Contact between the vehicle and the world's obstacles (sim/world.py): clearance, push-out, reports.

The vehicle is a sphere of its arm radius (`Airframe.arm_radius_m`). After every physics step the
plant measures the clearance from the sphere to the nearest obstacle. A contact is plastic, as the
ground's: the vehicle is put back on the obstacle's surface (along the signed distance's gradient)
and loses its velocity into it. It lasts from touching until the sphere is `RELEASE_M` clear (a
vehicle scraping along a wall is one contact); one that begins is reported once, as an event.
"""

from __future__ import annotations

import math

from .dynamics import PZ, VX, VY, VZ

CONTACT_M = 1e-6  # touching: the vehicle's sphere within this of an obstacle's surface
RELEASE_M = 0.05  # a contact ends once the sphere is this far from the surface


class ObstacleContact:
    """One vehicle's contact with the obstacles of a world: the state the plant steps and reports."""

    def __init__(self, world, radius_m: float):
        self.world = world
        self.radius_m = radius_m
        self.collision = False  # touching now
        self.collisions = 0  # contacts begun so far
        self.clearance_m = math.inf
        self.events: list = []  # (time_us, severity, text) not yet taken

    def check(self, x: list, time_us: int, h: float = 0.0) -> list:
        """The state `x` (sim.dynamics order) after contact: `x` itself, or the state put back on the
        surface. A new contact is reported with the vehicle time at the end of the physics step of
        length `h` that starts at `time_us`, and the speed it hit with."""
        world = self.world
        d, k = world.nearest(x[0], x[1], -x[PZ])
        self.clearance_m = d - self.radius_m
        # in contact from touching until 5 cm clear: a vehicle scraping along a wall is one contact
        hit = self.clearance_m < CONTACT_M or (self.collision and self.clearance_m < RELEASE_M)
        out = push_out(world, x, -self.clearance_m) if self.clearance_m < 0.0 else x
        if hit and not self.collision:
            self.collisions += 1
            t_us = time_us + int(round(h * 1e6))
            v = math.sqrt(x[VX] * x[VX] + x[VY] * x[VY] + x[VZ] * x[VZ])
            self.events.append((t_us, 2, f"Collision: {world.describe(k)} at {v:.1f} m/s"))
        self.collision = hit
        return out

    def take_events(self):
        """The reports since the last call, (time_us, MAVLink severity, text); () when there are none."""
        if not self.events:
            return ()
        out, self.events = self.events, []
        return out


def push_out(world, x: list, depth: float) -> list:
    """`x` moved `depth` along the nearest obstacle's outward normal, without its velocity into it
    (a new list); `x` itself where the normal is undefined."""
    n, e, a = x[0], x[1], -x[PZ]
    eps = 1e-5
    gn = world.distance_m(n + eps, e, a) - world.distance_m(n - eps, e, a)
    ge = world.distance_m(n, e + eps, a) - world.distance_m(n, e - eps, a)
    ga = world.distance_m(n, e, a + eps) - world.distance_m(n, e, a - eps)
    norm = math.sqrt(gn * gn + ge * ge + ga * ga)
    if norm == 0.0:
        return x
    un, ue, ud = gn / norm, ge / norm, -ga / norm  # outward, NED
    x = list(x)
    x[0] += un * depth
    x[1] += ue * depth
    x[PZ] += ud * depth
    v_in = x[VX] * un + x[VY] * ue + x[VZ] * ud
    if v_in < 0.0:
        x[VX] -= v_in * un
        x[VY] -= v_in * ue
        x[VZ] -= v_in * ud
    return x
