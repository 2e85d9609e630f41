#!/usr/bin/env python3
"""Upload a geofence, read it back, fly out of it and watch the vehicle stop at its edge (mavsdk native binding).

    python examples/native/geofence.py [URL]   # default udpin://0.0.0.0:14540

A square inclusion polygon (40 m a side, centred on the vehicle) and an exclusion circle beside it.
With PX4's default GF_ACTION (2, Hold) the vehicle switches to Hold when it crosses the fence; the
script then returns, lands and clears the fence. Exits 0 on success, 1 on failure.
"""

import asyncio
import math
import sys
import time

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.geofence import GeofenceAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.geofence import Circle, FenceType, GeofenceData, Point, Polygon
from mavsdk.plugins.telemetry import FlightMode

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
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(URL)
        t0 = time.monotonic()
        print(f"waiting for a vehicle on {URL} ...", flush=True)
        system = await mavsdk.first_autopilot(timeout_s=30.0)
        if system is None:
            raise RuntimeError("no autopilot found")
        telemetry, action, geofence = TelemetryAsync(system), ActionAsync(system), GeofenceAsync(system)
        async for health in telemetry.subscribe_health():
            if health.is_global_position_ok and health.is_home_position_ok and health.is_armable:
                break
        print(f"connect-to-armable {time.monotonic() - t0:.2f} s", flush=True)
        home = await telemetry.home()
        lat0, lon0 = home.latitude_deg, home.longitude_deg

        corners = [offset(lat0, lon0, n, e) for n, e in ((-HALF_SIDE_M, -HALF_SIDE_M), (-HALF_SIDE_M, HALF_SIDE_M),
                                                          (HALF_SIDE_M, HALF_SIDE_M), (HALF_SIDE_M, -HALF_SIDE_M))]
        square = Polygon([Point(lat, lon) for lat, lon in corners], FenceType.INCLUSION)
        lat_c, lon_c = offset(lat0, lon0, 0.0, 12.0)
        pond = Circle(Point(lat_c, lon_c), 4.0, FenceType.EXCLUSION)
        await geofence.upload_geofence(GeofenceData([square], [pond]))
        back = await geofence.download_geofence()
        if len(back.polygons) != 1 or len(back.polygons[0].points) != 4 or len(back.circles) != 1:
            raise RuntimeError(f"geofence read back differs: {back}")
        print(f"geofence uploaded and read back: 1 polygon of 4 vertices, 1 circle of "
              f"{back.circles[0].radius:.0f} m", flush=True)

        await action.set_takeoff_altitude(ALT_M)
        await action.arm()
        await action.takeoff()
        async for mode in telemetry.subscribe_flight_mode():
            if mode == FlightMode.HOLD:
                break
        pos = await telemetry.position()
        print(f"in air at {pos.relative_altitude_m:.1f} m; flying 60 m north, out of the fence", flush=True)
        lat_t, lon_t = offset(lat0, lon0, 60.0, 0.0)
        texts = asyncio.ensure_future(_wait_text(telemetry.subscribe_status_text(), "Geofence breached"))
        await action.goto_location(lat_t, lon_t, pos.absolute_altitude_m, 0.0)
        print(f"vehicle says: {await texts}", flush=True)
        async for v in telemetry.subscribe_velocity_ned():  # the fence's action (Hold): it stops there
            if math.hypot(v.north_m_s, v.east_m_s) < 0.2:
                break
        if await telemetry.flight_mode() != FlightMode.HOLD:
            raise RuntimeError("not in Hold after the breach")
        async for pos in telemetry.subscribe_position():
            break
        n = north_of(lat0, pos.latitude_deg)
        print(f"geofence breached: Hold {n:.1f} m north of home (fence at {HALF_SIDE_M:.0f} m)", flush=True)
        if not HALF_SIDE_M - 2.0 < n < HALF_SIDE_M + 15.0:
            raise RuntimeError(f"the fence did not stop the vehicle near its edge ({n:.1f} m)")

        await action.return_to_launch()
        async for armed in telemetry.subscribe_armed():
            if not armed:
                break
        print("returned, landed and disarmed", flush=True)
        await geofence.clear_geofence()
        back = await geofence.download_geofence()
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
