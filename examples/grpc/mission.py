#!/usr/bin/env python3
"""Fly a waypoint mission, then return to launch and land (mavsdk-grpc binding).

    python examples/grpc/mission.py [URL]        # default udpin://0.0.0.0:14540

The same flow as examples/native/mission.py. Exits 0 on success, 1 on failure.
"""

import asyncio
import math
import sys
import time

from mavsdk_grpc.mission import MissionItem, MissionPlan
from mavsdk_grpc.telemetry import FlightMode

from free_port_server import connected_system

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
ALT_M = 10.0
LEG_M = 20.0
TIMEOUT_S = 240.0
NAN = float("nan")


def offset(lat, lon, north_m, east_m):
    return (lat + north_m / 111_320.0, lon + east_m / (111_320.0 * math.cos(math.radians(lat))))


def waypoint(lat, lon):
    # mavsdk_grpc's MissionItem takes every field, in this order.
    return MissionItem(lat, lon, ALT_M, 5.0, False, NAN, NAN, MissionItem.CameraAction.NONE, NAN, NAN, 1.5, NAN, NAN,
                       MissionItem.VehicleAction.NONE)


async def run() -> None:
    t0 = time.monotonic()
    print(f"waiting for a vehicle on {URL} ...", flush=True)
    async with connected_system(URL) as drone:
        async for health in drone.telemetry.health():
            if health.is_armable and health.is_global_position_ok and health.is_home_position_ok:
                break
        print(f"connect-to-armable {time.monotonic() - t0:.2f} s", flush=True)
        async for home in drone.telemetry.home():
            break

        corners = [(LEG_M, 0.0), (LEG_M, LEG_M), (0.0, LEG_M), (0.0, 0.0)]
        items = [waypoint(*offset(home.latitude_deg, home.longitude_deg, n, e)) for n, e in corners]
        await drone.mission.set_return_to_launch_after_mission(True)
        await drone.action.set_return_to_launch_altitude(ALT_M)
        print(f"uploading {len(items)} waypoints + return to launch", flush=True)
        await drone.mission.upload_mission(MissionPlan(items))
        back = await drone.mission.download_mission()
        if len(back.mission_items) != len(items):
            raise RuntimeError(f"downloaded {len(back.mission_items)} items, uploaded {len(items)}")
        print("mission read back intact", flush=True)

        print("arming", flush=True)
        await drone.action.arm()
        print("starting mission", flush=True)
        await drone.mission.start_mission()

        seen = set()
        async for progress in drone.mission.mission_progress():
            if progress.current not in seen:
                seen.add(progress.current)
                print(f"mission progress {progress.current}/{progress.total}", flush=True)
            if progress.current == progress.total and await drone.mission.is_mission_finished():
                break
        print("mission finished", flush=True)
        # The RETURN_TO_LAUNCH item MAVSDK appended hands over to return mode, as PX4's navigator does.
        async for mode in drone.telemetry.flight_mode():
            if mode == FlightMode.RETURN_TO_LAUNCH:
                break
        print(f"flight mode {mode}: returning to launch", flush=True)

        async for armed in drone.telemetry.armed():
            if not armed:
                break
        async for pos in drone.telemetry.position():
            break
        # Home is where the vehicle armed (PX4 sets it at arming): RTL must land there.
        async for home in drone.telemetry.home():
            break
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
