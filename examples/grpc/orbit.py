#!/usr/bin/env python3
"""Take off, orbit a point 20 m north of home, leave the orbit, land (mavsdk-grpc binding).

    python examples/grpc/orbit.py [URL]            # default udpin://0.0.0.0:14540

The same flow as examples/native/orbit.py. Exits 0 on success, 1 on failure.
"""

import asyncio
import math
import sys
import time

from mavsdk_grpc.action import OrbitYawBehavior
from mavsdk_grpc.telemetry import FlightMode

from free_port_server import connected_system

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
RADIUS_M = 10.0
SPEED_M_S = 3.0
ALT_M = 12.0
TIMEOUT_S = 180.0


def offset(lat, lon, north_m, east_m):
    """lat/lon moved by north/east metres (flat earth, fine for a few hundred metres)."""
    return (lat + north_m / 111_320.0, lon + east_m / (111_320.0 * math.cos(math.radians(lat))))


def polar(center, lat, lon):
    """(distance m, bearing rad from north) of lat/lon seen from the centre."""
    n = (lat - center[0]) * 111_320.0
    e = (lon - center[1]) * 111_320.0 * math.cos(math.radians(center[0]))
    return math.hypot(n, e), math.atan2(e, n)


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

        await drone.action.set_takeoff_altitude(ALT_M)
        await drone.action.arm()
        await drone.action.takeoff()
        async for pos in drone.telemetry.position():
            if pos.relative_altitude_m >= ALT_M - 0.5:
                break
        print(f"in air at {pos.relative_altitude_m:.1f} m", flush=True)

        center = offset(home.latitude_deg, home.longitude_deg, 20.0, 0.0)
        print(f"orbit: radius {RADIUS_M:.0f} m, {SPEED_M_S:.0f} m/s around a point 20 m north", flush=True)
        await drone.action.do_orbit(RADIUS_M, SPEED_M_S, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER,
                                    center[0], center[1], home.absolute_altitude_m + ALT_M)
        async for mode in drone.telemetry.flight_mode():
            if mode == FlightMode.POSCTL:
                break
        print(f"flight mode {mode} (PX4's POSCTL.ORBIT)", flush=True)

        async for pos in drone.telemetry.position():
            dist, _ = polar(center, pos.latitude_deg, pos.longitude_deg)
            if abs(dist - RADIUS_M) < 1.0 and abs(pos.relative_altitude_m - ALT_M) < 1.0:
                break
        print(f"on the circle: {dist:.1f} m from the centre at {pos.relative_altitude_m:.1f} m", flush=True)
        _, start = polar(center, pos.latitude_deg, pos.longitude_deg)
        worst = 0.0
        async for pos in drone.telemetry.position():
            dist, bearing = polar(center, pos.latitude_deg, pos.longitude_deg)
            worst = max(worst, abs(dist - RADIUS_M))
            turned = math.degrees((bearing - start) % (2 * math.pi))
            if 90.0 < turned < 180.0:
                break
        print(f"went {turned:.0f} deg round clockwise, within {worst:.1f} m of the radius", flush=True)
        if worst > 2.0:
            raise RuntimeError("did not keep to the circle")

        await drone.action.hold()
        async for mode in drone.telemetry.flight_mode():
            if mode == FlightMode.HOLD:
                break
        print("left the orbit: HOLD", flush=True)
        await drone.action.land()
        async for armed in drone.telemetry.armed():
            if not armed:
                break
        print("landed and disarmed", flush=True)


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
