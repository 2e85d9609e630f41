#!/usr/bin/env python3
"""Arm, take off to 5 m, hover, land and wait for the auto-disarm (mavsdk native binding).

    python examples/native/takeoff_and_land.py [URL]   # default udpin://0.0.0.0:14540

Exits 0 on success, 1 on failure.
"""

import asyncio
import sys
import time

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.telemetry import FlightMode

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
ALT_M = 5.0
TIMEOUT_S = 120.0


async def run() -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(URL)
        t0 = time.monotonic()
        print(f"waiting for a vehicle on {URL} ...", flush=True)
        system = await mavsdk.first_autopilot(timeout_s=30.0)
        if system is None:
            raise RuntimeError("no autopilot found")
        telemetry, action = TelemetryAsync(system), ActionAsync(system)

        async for health in telemetry.subscribe_health():
            if (health.is_gyrometer_calibration_ok and health.is_accelerometer_calibration_ok
                    and health.is_magnetometer_calibration_ok and health.is_local_position_ok
                    and health.is_global_position_ok and health.is_home_position_ok and health.is_armable):
                break
        print(f"connect-to-armable {time.monotonic() - t0:.2f} s (health all ok, armable)", flush=True)

        await action.set_takeoff_altitude(ALT_M)
        print("arming", flush=True)
        await action.arm()
        async for armed in telemetry.subscribe_armed():
            if armed:
                break
        print("armed; taking off", flush=True)
        await action.takeoff()
        async for in_air in telemetry.subscribe_in_air():
            if in_air:
                break
        async for pos in telemetry.subscribe_position():
            if pos.relative_altitude_m >= ALT_M - 0.3:
                break
        print(f"in air at {pos.relative_altitude_m:.2f} m", flush=True)
        async for mode in telemetry.subscribe_flight_mode():
            if mode == FlightMode.HOLD:
                break
        print(f"flight mode {mode.name}: takeoff complete", flush=True)

        print("landing", flush=True)
        await action.land()
        async for armed in telemetry.subscribe_armed():
            if not armed:
                break
        pos = await telemetry.position()
        in_air = await telemetry.in_air()
        print(f"landed and disarmed at {pos.relative_altitude_m:.2f} m, in_air={in_air}", flush=True)
        if abs(pos.relative_altitude_m) > 0.5 or in_air:
            raise RuntimeError("not on the ground after landing")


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
