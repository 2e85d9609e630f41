#!/usr/bin/env python3
"""Fly a waypoint mission, then return to launch and land (mavsdk native binding).

    python examples/native/mission.py [URL]        # default udpin://0.0.0.0:14540

Uploads four waypoints around home (10 m up, 5 m/s), reads the mission back, arms,
starts it (the vehicle takes off by itself, as PX4 does when a mission starts on the
ground), prints progress, sees the return-to-launch item at the end hand over to return
mode (set_return_to_launch_after_mission), and waits until it has landed at home and
disarmed. Exits 0 on success, 1 on failure.
"""

import asyncio
import math
import sys
import time

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mission import MissionAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.mission import MissionItem, MissionPlan
from mavsdk.plugins.telemetry import FlightMode

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
ALT_M = 10.0
LEG_M = 20.0
TIMEOUT_S = 240.0


def offset(lat, lon, north_m, east_m):
    """lat/lon moved by north/east metres (flat earth, fine for a few hundred metres)."""
    return (lat + north_m / 111_320.0, lon + east_m / (111_320.0 * math.cos(math.radians(lat))))


def waypoint(lat, lon):
    return MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=ALT_M, speed_m_s=5.0,
                       is_fly_through=False, acceptance_radius_m=1.5)


async def run() -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(URL)
        t0 = time.monotonic()
        print(f"waiting for a vehicle on {URL} ...", flush=True)
        system = await mavsdk.first_autopilot(timeout_s=30.0)
        if system is None:
            raise RuntimeError("no autopilot found")
        telemetry, action, mission = TelemetryAsync(system), ActionAsync(system), MissionAsync(system)

        async for health in telemetry.subscribe_health():
            if health.is_armable and health.is_global_position_ok and health.is_home_position_ok:
                break
        print(f"connect-to-armable {time.monotonic() - t0:.2f} s", flush=True)
        home = await telemetry.home()

        corners = [(LEG_M, 0.0), (LEG_M, LEG_M), (0.0, LEG_M), (0.0, 0.0)]
        items = [waypoint(*offset(home.latitude_deg, home.longitude_deg, n, e)) for n, e in corners]
        plan = MissionPlan(items)
        await mission.set_return_to_launch_after_mission(True)
        await action.set_return_to_launch_altitude(ALT_M)
        print(f"uploading {len(items)} waypoints + return to launch", flush=True)
        await mission.upload_mission(plan)
        back = await mission.download_mission()
        if len(back.mission_items) != len(items):
            raise RuntimeError(f"downloaded {len(back.mission_items)} items, uploaded {len(items)}")
        print("mission read back intact", flush=True)

        print("arming", flush=True)
        await action.arm()
        print("starting mission", flush=True)
        await mission.start_mission()

        seen = set()
        async for progress in mission.subscribe_mission_progress():
            if progress.current not in seen:
                seen.add(progress.current)
                print(f"mission progress {progress.current}/{progress.total}", flush=True)
            if progress.current == progress.total and await mission.is_mission_finished():
                break
        print("mission finished", flush=True)
        # The RETURN_TO_LAUNCH item MAVSDK appended hands over to return mode, as PX4's navigator does.
        async for mode in telemetry.subscribe_flight_mode():
            if mode == FlightMode.RETURN_TO_LAUNCH:
                break
        print(f"flight mode {mode.name}: returning to launch", flush=True)

        async for armed in telemetry.subscribe_armed():
            if not armed:
                break
        pos = await telemetry.position()
        # Home is where the vehicle armed (PX4 sets it at arming): RTL must land there.
        home = await telemetry.home()
        dist = math.hypot((pos.latitude_deg - home.latitude_deg) * 111_320.0,
                          (pos.longitude_deg - home.longitude_deg) * 111_320.0
                          * math.cos(math.radians(home.latitude_deg)))
        print(f"landed and disarmed {dist:.1f} m from home, altitude {pos.relative_altitude_m:.2f} m", flush=True)
        if dist > 3.0 or abs(pos.relative_altitude_m) > 1.0:
            raise RuntimeError("did not land at home")


def main() -> int:
    try:
        asyncio.run(asyncio.wait_for(run(), TIMEOUT_S))
    except Exception as e:  # noqa: BLE001 - an example reports any failure and exits non-zero
        print(f"FAILED: {type(e).__name__}: {e}", flush=True)
        return 1
    print("OK", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
