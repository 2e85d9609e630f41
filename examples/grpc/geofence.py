#!/usr/bin/env python3
"""Upload a geofence, read it back, fly out of it and watch the vehicle stop at its edge (mavsdk-grpc binding).

    python examples/grpc/geofence.py [URL]   # default udpin://0.0.0.0:14540

The same flow as examples/native/geofence.py. Exits 0 on success, 1 on failure.
"""

import asyncio
import math
import sys
import time

from mavsdk_grpc.geofence import Circle, FenceType, GeofenceData, Point, Polygon
from mavsdk_grpc.telemetry import FlightMode

from free_port_server import connected_system

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
ALT_M = 5.0
HALF_SIDE_M = 20.0
TIMEOUT_S = 150.0
EARTH_R = 6371000.0


def offset(lat, lon, north_m, east_m):
    return (lat + math.degrees(north_m / EARTH_R),
            lon + math.degrees(east_m / (EARTH_R * math.cos(math.radians(lat)))))


def north_of(lat0, lat):
    return math.radians(lat - lat0) * EARTH_R


async def _wait_text(stream, start: str) -> str:
    async for t in stream:
        if t.text.startswith(start):
            return t.text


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

        corners = [offset(lat0, lon0, n, e) for n, e in ((-HALF_SIDE_M, -HALF_SIDE_M), (-HALF_SIDE_M, HALF_SIDE_M),
                                                          (HALF_SIDE_M, HALF_SIDE_M), (HALF_SIDE_M, -HALF_SIDE_M))]
        square = Polygon([Point(lat, lon) for lat, lon in corners], FenceType.INCLUSION)
        lat_c, lon_c = offset(lat0, lon0, 0.0, 12.0)
        pond = Circle(Point(lat_c, lon_c), 4.0, FenceType.EXCLUSION)
        await drone.geofence.upload_geofence(GeofenceData([square], [pond]))
        back = await drone.geofence.download_geofence()
        if len(back.polygons) != 1 or len(back.polygons[0].points) != 4 or len(back.circles) != 1:
            raise RuntimeError(f"geofence read back differs: {back}")
        print(f"geofence uploaded and read back: 1 polygon of 4 vertices, 1 circle of "
              f"{back.circles[0].radius:.0f} m", flush=True)

        await drone.action.set_takeoff_altitude(ALT_M)
        await drone.action.arm()
        await drone.action.takeoff()
        async for mode in drone.telemetry.flight_mode():
            if mode == FlightMode.HOLD:
                break
        async for pos in drone.telemetry.position():
            break
        print(f"in air at {pos.relative_altitude_m:.1f} m; flying 60 m north, out of the fence", flush=True)
        lat_t, lon_t = offset(lat0, lon0, 60.0, 0.0)
        texts = asyncio.ensure_future(_wait_text(drone.telemetry.status_text(), "Geofence breached"))
        await drone.action.goto_location(lat_t, lon_t, pos.absolute_altitude_m, 0.0)
        print(f"vehicle says: {await texts}", flush=True)
        async for v in drone.telemetry.velocity_ned():  # the fence's action (Hold): it stops there
            if math.hypot(v.north_m_s, v.east_m_s) < 0.2:
                break
        async for mode in drone.telemetry.flight_mode():
            if mode != FlightMode.HOLD:
                raise RuntimeError("not in Hold after the breach")
            break
        async for pos in drone.telemetry.position():
            break
        n = north_of(lat0, pos.latitude_deg)
        print(f"geofence breached: Hold {n:.1f} m north of home (fence at {HALF_SIDE_M:.0f} m)", flush=True)
        if not HALF_SIDE_M - 2.0 < n < HALF_SIDE_M + 15.0:
            raise RuntimeError(f"the fence did not stop the vehicle near its edge ({n:.1f} m)")

        await drone.action.return_to_launch()
        async for armed in drone.telemetry.armed():
            if not armed:
                break
        print("returned, landed and disarmed", flush=True)
        await drone.geofence.clear_geofence()
        back = await drone.geofence.download_geofence()
        if back.polygons or back.circles:
            raise RuntimeError("the geofence is still there after clearing it")
        print("geofence cleared", flush=True)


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
