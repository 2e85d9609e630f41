#!/usr/bin/env python3
"""Take off, follow a walking target with follow_me, stop, land (mavsdk-grpc binding).

    python examples/grpc/follow_me.py [URL]        # default udpin://0.0.0.0:14540

The same flow as examples/native/follow_me.py (see there).
Exits 0 on success, 1 on failure.
"""

import asyncio
import math
import sys
import time

from mavsdk_grpc.follow_me import Config, TargetLocation
from mavsdk_grpc.telemetry import FlightMode

from free_port_server import connected_system

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
HEIGHT_M = 10.0
DISTANCE_M = 8.0
WALK_M_S = 1.0  # wall-clock
WALK_M = 12.0
TIMEOUT_S = 180.0
NAN = float("nan")


def offset(lat, lon, north_m, east_m):
    """lat/lon moved by north/east metres (flat earth, fine for a few hundred metres)."""
    return (lat + north_m / 111_320.0, lon + east_m / (111_320.0 * math.cos(math.radians(lat))))


def north_east(home, lat, lon):
    return ((lat - home.latitude_deg) * 111_320.0,
            (lon - home.longitude_deg) * 111_320.0 * math.cos(math.radians(home.latitude_deg)))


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

        # mavsdk_grpc's Config takes every field, in this order.
        await drone.follow_me.set_config(Config(HEIGHT_M, DISTANCE_M, 0.1, Config.FollowAltitudeMode.CONSTANT, 5.0,
                                                180.0))
        cfg = await drone.follow_me.get_config()
        print(f"follow config: {cfg.follow_distance_m:.0f} m at {cfg.follow_angle_deg:.0f} deg, "
              f"{cfg.follow_height_m:.0f} m high", flush=True)

        await drone.action.set_takeoff_altitude(HEIGHT_M)
        await drone.action.arm()
        await drone.action.takeoff()
        async for pos in drone.telemetry.position():
            if pos.relative_altitude_m >= HEIGHT_M - 0.5:
                break
        print(f"in air at {pos.relative_altitude_m:.1f} m", flush=True)

        def target_at(north_m):
            lat, lon = offset(home.latitude_deg, home.longitude_deg, north_m, 0.0)
            return TargetLocation(lat, lon, home.absolute_altitude_m, NAN, NAN, NAN)

        await drone.follow_me.start()
        async for mode in drone.telemetry.flight_mode():
            if mode == FlightMode.FOLLOW_ME:
                break
        # The follow_me plugin turns active on the HEARTBEAT it reads itself, which may come just after
        # telemetry has reported the mode; set_target_location answers NOT_ACTIVE until then.
        while not await drone.follow_me.is_active():
            await asyncio.sleep(0.05)
        print(f"flight mode {mode}", flush=True)

        start, walked = time.monotonic(), 0.0
        while walked < WALK_M:
            walked = min(WALK_M, WALK_M_S * (time.monotonic() - start))
            await drone.follow_me.set_target_location(target_at(10.0 + walked))
            await asyncio.sleep(0.25)
        print(f"target walked {walked:.0f} m north", flush=True)
        goal = 10.0 + WALK_M - DISTANCE_M
        deadline = time.monotonic() + 60.0
        while True:
            await drone.follow_me.set_target_location(target_at(10.0 + WALK_M))
            async for pos in drone.telemetry.position():
                break
            n, e = north_east(home, pos.latitude_deg, pos.longitude_deg)
            if abs(n - goal) < 1.5 and abs(e) < 1.5 and abs(pos.relative_altitude_m - HEIGHT_M) < 1.0:
                break
            if time.monotonic() > deadline:
                raise RuntimeError(f"not behind the target: {n:.1f} m north, {e:.1f} m east")
            await asyncio.sleep(0.25)
        print(f"following {10.0 + WALK_M - n:.1f} m behind the target at {pos.relative_altitude_m:.1f} m", flush=True)

        await drone.follow_me.stop()
        async for mode in drone.telemetry.flight_mode():
            if mode == FlightMode.HOLD:
                break
        print("follow me stopped: HOLD", flush=True)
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
