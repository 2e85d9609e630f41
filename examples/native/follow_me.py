#!/usr/bin/env python3
"""Take off, follow a walking target with follow_me, stop, land (mavsdk native binding).

    python examples/native/follow_me.py [URL]      # default udpin://0.0.0.0:14540

`follow_me.set_config` writes PX4's FLW_TGT_* parameters (8 m behind, 10 m above home);
`follow_me.start` selects AUTO.FOLLOW_TARGET, after which MAVSDK sends every
`set_target_location` as FOLLOW_TARGET (and repeats the last one each second). The target
starts 10 m north of home and walks north; it reports positions only (velocity NaN, as a
phone without a velocity fix would), so the vehicle estimates the target's motion itself. The
script checks the vehicle keeps station 8 m behind it, then `follow_me.stop` (Hold) and lands.
The walk is paced in wall-clock time: at a speed factor F the vehicle sees it F times slower.
Exits 0 on success, 1 on failure.
"""

import asyncio
import math
import sys
import time

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.follow_me import FollowMeAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.follow_me import Config, TargetLocation
from mavsdk.plugins.telemetry import FlightMode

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
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(URL)
        t0 = time.monotonic()
        print(f"waiting for a vehicle on {URL} ...", flush=True)
        system = await mavsdk.first_autopilot(timeout_s=30.0)
        if system is None:
            raise RuntimeError("no autopilot found")
        telemetry, action, follow = TelemetryAsync(system), ActionAsync(system), FollowMeAsync(system)

        async for health in telemetry.subscribe_health():
            if health.is_armable and health.is_global_position_ok and health.is_home_position_ok:
                break
        print(f"connect-to-armable {time.monotonic() - t0:.2f} s", flush=True)
        home = await telemetry.home()

        await follow.set_config(Config(follow_height_m=HEIGHT_M, follow_distance_m=DISTANCE_M, responsiveness=0.1,
                                       altitude_mode=Config.FollowAltitudeMode.CONSTANT,
                                       max_tangential_vel_m_s=5.0, follow_angle_deg=180.0))
        cfg = await follow.get_config()
        print(f"follow config: {cfg.follow_distance_m:.0f} m at {cfg.follow_angle_deg:.0f} deg, "
              f"{cfg.follow_height_m:.0f} m high", flush=True)

        await action.set_takeoff_altitude(HEIGHT_M)
        await action.arm()
        await action.takeoff()
        async for pos in telemetry.subscribe_position():
            if pos.relative_altitude_m >= HEIGHT_M - 0.5:
                break
        print(f"in air at {pos.relative_altitude_m:.1f} m", flush=True)

        def target_at(north_m):
            lat, lon = offset(home.latitude_deg, home.longitude_deg, north_m, 0.0)
            return TargetLocation(latitude_deg=lat, longitude_deg=lon, absolute_altitude_m=home.absolute_altitude_m,
                                  velocity_x_m_s=NAN, velocity_y_m_s=NAN, velocity_z_m_s=NAN)

        await follow.start()
        async for mode in telemetry.subscribe_flight_mode():
            if mode == FlightMode.FOLLOW_ME:
                break
        # The follow_me plugin turns active on the HEARTBEAT it reads itself, which may come just after
        # telemetry has reported the mode; set_target_location answers NOT_ACTIVE until then.
        while not await follow.is_active():
            await asyncio.sleep(0.05)
        print(f"flight mode {mode.name}", flush=True)

        start, walked = time.monotonic(), 0.0
        while walked < WALK_M:
            walked = min(WALK_M, WALK_M_S * (time.monotonic() - start))
            await follow.set_target_location(target_at(10.0 + walked))
            await asyncio.sleep(0.25)
        print(f"target walked {walked:.0f} m north", flush=True)
        goal = 10.0 + WALK_M - DISTANCE_M
        deadline = time.monotonic() + 60.0
        while True:
            await follow.set_target_location(target_at(10.0 + WALK_M))
            pos = await telemetry.position()
            n, e = north_east(home, pos.latitude_deg, pos.longitude_deg)
            if abs(n - goal) < 1.5 and abs(e) < 1.5 and abs(pos.relative_altitude_m - HEIGHT_M) < 1.0:
                break
            if time.monotonic() > deadline:
                raise RuntimeError(f"not behind the target: {n:.1f} m north, {e:.1f} m east")
            await asyncio.sleep(0.25)
        print(f"following {10.0 + WALK_M - n:.1f} m behind the target at {pos.relative_altitude_m:.1f} m", flush=True)

        await follow.stop()
        async for mode in telemetry.subscribe_flight_mode():
            if mode == FlightMode.HOLD:
                break
        print("follow me stopped: HOLD", flush=True)
        await action.land()
        async for armed in telemetry.subscribe_armed():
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
