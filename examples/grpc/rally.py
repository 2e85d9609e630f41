#!/usr/bin/env python3
"""Upload a rally point, fly away, return: the vehicle lands at the rally point, the closest safe point
(PX4's RTL_TYPE 0: home or a rally point, whichever is closer) (mavsdk-grpc binding).

    python examples/grpc/rally.py [URL]   # default udpin://0.0.0.0:14540

The same flow as examples/native/rally.py. Exits 0 on success, 1 on failure.
"""

import asyncio
import math
import sys
import time

from mavsdk_grpc.mission_raw import MissionItem
from mavsdk_grpc.telemetry import FlightMode

from free_port_server import connected_system

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
ALT_M = 5.0
TIMEOUT_S = 150.0
EARTH_R = 6371000.0
MAV_CMD_NAV_RALLY_POINT, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAV_MISSION_TYPE_RALLY = 5100, 6, 2


def offset(lat, lon, north_m, east_m):
    return (lat + math.degrees(north_m / EARTH_R),
            lon + math.degrees(east_m / (EARTH_R * math.cos(math.radians(lat)))))


def distance_m(lat1, lon1, lat2, lon2):
    n = math.radians(lat2 - lat1) * EARTH_R
    e = math.radians(lon2 - lon1) * EARTH_R * math.cos(math.radians(lat1))
    return math.hypot(n, e)


async def run() -> None:
    t0 = time.monotonic()
    print(f"waiting for a vehicle on {URL} ...", flush=True)
    async with connected_system(URL) as drone:
        async for health in drone.telemetry.health():
            if health.is_global_position_ok and health.is_home_position_ok and health.is_armable:
                break
        print(f"connect-to-armable {time.monotonic() - t0:.2f} s", flush=True)
        async for home in drone.telemetry.home():
            break
        lat0, lon0 = home.latitude_deg, home.longitude_deg
        lat_r, lon_r = offset(lat0, lon0, 25.0, 25.0)
        await drone.mission_raw.upload_rally_points([
            MissionItem(0, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAV_CMD_NAV_RALLY_POINT, 0, 1, 0.0, 0.0, 0.0, 0.0,
                        round(lat_r * 1e7), round(lon_r * 1e7), 0.0, MAV_MISSION_TYPE_RALLY)])
        back = await drone.mission_raw.download_rallypoints()
        if len(back) != 1 or back[0].command != MAV_CMD_NAV_RALLY_POINT:
            raise RuntimeError(f"rally points read back differ: {back}")
        print("rally point uploaded and read back, 35 m north-east of home", flush=True)

        await drone.action.set_takeoff_altitude(ALT_M)
        await drone.action.set_return_to_launch_altitude(10.0)
        await drone.action.arm()
        await drone.action.takeoff()
        async for mode in drone.telemetry.flight_mode():
            if mode == FlightMode.HOLD:
                break
        async for pos in drone.telemetry.position():
            break
        lat_t, lon_t = offset(lat0, lon0, 45.0, 10.0)
        await drone.action.goto_location(lat_t, lon_t, pos.absolute_altitude_m, 0.0)
        async for pos in drone.telemetry.position():
            if distance_m(pos.latitude_deg, pos.longitude_deg, lat_t, lon_t) < 1.0:
                break
        print("45 m out; returning", flush=True)
        await drone.action.return_to_launch()
        async for armed in drone.telemetry.armed():
            if not armed:
                break
        async for pos in drone.telemetry.position():
            break
        d_rally = distance_m(pos.latitude_deg, pos.longitude_deg, lat_r, lon_r)
        d_home = distance_m(pos.latitude_deg, pos.longitude_deg, lat0, lon0)
        print(f"landed {d_rally:.1f} m from the rally point ({d_home:.1f} m from home)", flush=True)
        if d_rally > 2.0:
            raise RuntimeError("the return did not land at the rally point")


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
