#!/usr/bin/env python3
"""Seed 002's obstacle avoidance as a companion program: find the obstacles in the range image, take each
one's centre and radius, fly around them on boundary points to a goal (mavsdk native, offboard).

    python examples/native/avoidance.py [URL] [GOAL_N GOAL_E]   # default udpin://0.0.0.0:14540, 25 0

The vehicle needs a range sensor and obstacles (`fcuemu sitl --speed 4 --world seed002-avoidance`: that
scenario's pillar, wall and rangefinder ring): the fcu streams the sensor as OBSTACLE_DISTANCE, read here with MAVSDK's MavlinkDirect
plugin. The detector, planner and merge are fcuemu's (`fcuemu.tools.avoidance`: the Detector interface,
the geometric detector; `DETECTORS["learned"]` is the CNN of tools/detector/, with onnxruntime); flying is plain MAVSDK offboard: position setpoints on a point kept
LEAD_M ahead of the vehicle along the planned path. It looks again every second while on the leg to the
goal, so an obstacle hidden at first is passed as well. A "Collision: ..." STATUSTEXT from the vehicle
fails the run. Exits 0 on success, 1 on failure.
"""

import asyncio
import json
import math
import sys
import time
from types import SimpleNamespace

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.offboard import PositionNedYaw

from fcuemu.tools.avoidance import Pose, merge, plan_path, scan_from_obstacle_distance
from fcuemu.tools.detector import DETECTORS

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
GOAL_NE = (float(sys.argv[2]), float(sys.argv[3])) if len(sys.argv) > 3 else (25.0, 0.0)
ALT_M = 3.0
CLEARANCE_M = 1.5   # the boundary points' distance beyond each detected radius
LEAD_M = 1.5        # the setpoint runs this far ahead of the vehicle along the path
GOAL_TOLERANCE_M = 0.4
LOOK_EVERY_S = 1.0
TIMEOUT_S = 240.0


class Latest:
    """The newest OBSTACLE_DISTANCE and the vehicle's collision reports, kept by background tasks."""

    def __init__(self):
        self.scan = None
        self.collisions = []


async def watch_ranges(direct, latest: Latest) -> None:
    async for msg in direct.subscribe_message("OBSTACLE_DISTANCE"):
        latest.scan = scan_from_obstacle_distance(SimpleNamespace(**json.loads(msg.fields_json)))


async def watch_texts(telemetry, latest: Latest) -> None:
    async for st in telemetry.subscribe_status_text():
        if st.text.startswith("Collision"):
            latest.collisions.append(st.text)
            print(f"vehicle says: {st.text}", flush=True)


def point_ahead(pts, here, lead):
    """The point `lead` metres along the polyline past the nearest point to `here`."""
    best = (math.inf, 0.0)
    s0 = 0.0
    for i in range(len(pts) - 1):
        (a0, a1), (b0, b1) = pts[i], pts[i + 1]
        L = math.hypot(b0 - a0, b1 - a1)
        t = 0.0 if L == 0 else max(0.0, min(1.0, ((here[0] - a0) * (b0 - a0) + (here[1] - a1) * (b1 - a1)) / L / L))
        d = math.hypot(a0 + t * (b0 - a0) - here[0], a1 + t * (b1 - a1) - here[1])
        if d < best[0]:
            best = (d, s0 + t * L)
        s0 += L
    s = best[1] + lead
    for i in range(len(pts) - 1):
        (a0, a1), (b0, b1) = pts[i], pts[i + 1]
        L = math.hypot(b0 - a0, b1 - a1)
        if s <= L and L > 0:
            return (a0 + s / L * (b0 - a0), a1 + s / L * (b1 - a1)), i == len(pts) - 2
        s -= L
    return pts[-1], True


async def run() -> None:
    config = Configuration.create_with_component_type(ComponentType.COMPANION_COMPUTER)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(URL)
        t0 = time.monotonic()
        print(f"waiting for a vehicle on {URL} ...", flush=True)
        system = await mavsdk.first_autopilot(timeout_s=30.0)
        if system is None:
            raise RuntimeError("no autopilot found")
        telemetry, action, offboard = TelemetryAsync(system), ActionAsync(system), OffboardAsync(system)
        latest = Latest()
        tasks = [asyncio.ensure_future(watch_ranges(MavlinkDirectAsync(system), latest)),
                 asyncio.ensure_future(watch_texts(telemetry, latest))]
        try:
            await fly(telemetry, action, offboard, latest, t0)
        finally:
            for t in tasks:
                t.cancel()


async def fly(telemetry, action, offboard, latest: Latest, t0: float) -> None:
    async for health in telemetry.subscribe_health():
        if health.is_armable and health.is_local_position_ok:
            break
    print(f"connect-to-armable {time.monotonic() - t0:.2f} s", flush=True)
    deadline = time.monotonic() + 20.0
    while latest.scan is None:
        if time.monotonic() > deadline:
            raise RuntimeError("no OBSTACLE_DISTANCE from the vehicle (does it have a range sensor?)")
        await asyncio.sleep(0.1)
    print(f"range image: {len(latest.scan.ranges_m)} sectors of "
          f"{math.degrees(latest.scan.increment_rad):g} deg, {latest.scan.max_range_m:g} m", flush=True)

    await action.set_takeoff_altitude(ALT_M)
    await action.arm()
    await action.takeoff()
    async for pos in telemetry.subscribe_position():
        if pos.relative_altitude_m >= ALT_M - 0.3:
            break
    await asyncio.sleep(2.0)
    here = (await telemetry.position_velocity_ned()).position
    down = here.down_m
    print(f"in air at {pos.relative_altitude_m:.2f} m", flush=True)
    await offboard.set_position_ned(PositionNedYaw(here.north_m, here.east_m, down, 0.0))
    await offboard.start()
    print("offboard: planning to the goal", flush=True)

    detector = DETECTORS["geometric"]()
    known, pts, last_look = [], None, -math.inf
    end = time.monotonic() + TIMEOUT_S
    while True:
        if time.monotonic() > end:
            raise RuntimeError("goal not reached in time")
        p = (await telemetry.position_velocity_ned()).position
        yaw = math.radians((await telemetry.heading()).heading_deg)
        on_last_leg = pts is not None and point_ahead(pts, (p.north_m, p.east_m), 0.0)[1]
        if pts is None or (on_last_leg and time.monotonic() - last_look >= LOOK_EVERY_S):
            last_look = time.monotonic()
            found = detector.detect(latest.scan, Pose(p.north_m, p.east_m, yaw))
            before = len(known)
            known = merge(known, found)
            path = plan_path((p.north_m, p.east_m), GOAL_NE, known, CLEARANCE_M)
            if pts is None or len(known) > before:
                for d in known[before:]:
                    print(f"detected an obstacle at N {d.north_m:.1f} E {d.east_m:.1f}, radius {d.radius_m:.2f} m",
                          flush=True)
                for b in path[:-1]:
                    print(f"boundary point N {b[0]:.1f} E {b[1]:.1f}", flush=True)
            pts = [(p.north_m, p.east_m)] + path
        target, _ = point_ahead(pts, (p.north_m, p.east_m), LEAD_M)
        await offboard.set_position_ned(PositionNedYaw(target[0], target[1], down, 0.0))
        if math.hypot(p.north_m - GOAL_NE[0], p.east_m - GOAL_NE[1]) < GOAL_TOLERANCE_M:
            break
        await asyncio.sleep(0.05)
    print(f"reached the goal N {GOAL_NE[0]:g} E {GOAL_NE[1]:g} ({len(known)} obstacles passed)", flush=True)
    if latest.collisions:
        raise RuntimeError(f"collided: {latest.collisions[0]}")
    await offboard.stop()
    await action.land()
    async for armed in telemetry.subscribe_armed():
        if not armed:
            break
    print("landed and disarmed", flush=True)
    if latest.collisions:
        raise RuntimeError(f"collided: {latest.collisions[0]}")


def main() -> int:
    try:
        asyncio.run(asyncio.wait_for(run(), TIMEOUT_S + 60.0))
    except Exception as e:  # noqa: BLE001 - an example reports and exits non-zero
        print(f"FAILED: {e}", flush=True)
        return 1
    print("OK", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
