#!/usr/bin/env python3
"""Offboard position control: take off, fly a square of NED position setpoints, land (mavsdk native).

    python examples/native/offboard_position.py [URL]   # default udpin://0.0.0.0:14540

Each corner counts as reached when the vehicle is within 0.5 m of it (LOCAL_POSITION_NED).
Offboard needs a setpoint stream before it is started: MAVSDK sends the last setpoint
at 20 Hz (wall clock). The vehicle counts its offboard-loss timeout (COM_OF_LOSS_T) in
vehicle time, so run the vehicle at --speed 5 or less with this script.
Exits 0 on success, 1 on failure.
"""

import asyncio
import math
import sys
import time

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.offboard import PositionNedYaw

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
ALT_M = 5.0
SQUARE = [(8.0, 0.0, 0.0), (8.0, 8.0, 90.0), (0.0, 8.0, 180.0), (0.0, 0.0, 270.0)]  # north, east, yaw deg
TOLERANCE_M = 0.5
TIMEOUT_S = 150.0


async def wait_near(telemetry, n, e, d):
    async for pv in telemetry.subscribe_position_velocity_ned():
        p = pv.position
        err = math.sqrt((p.north_m - n) ** 2 + (p.east_m - e) ** 2 + (p.down_m - d) ** 2)
        if err < TOLERANCE_M:
            return err


async def run() -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(URL)
        t0 = time.monotonic()
        print(f"waiting for a vehicle on {URL} ...", flush=True)
        system = await mavsdk.first_autopilot(timeout_s=30.0)
        if system is None:
            raise RuntimeError("no autopilot found")
        telemetry, action, offboard = TelemetryAsync(system), ActionAsync(system), OffboardAsync(system)

        async for health in telemetry.subscribe_health():
            if health.is_armable and health.is_local_position_ok:
                break
        print(f"connect-to-armable {time.monotonic() - t0:.2f} s", flush=True)

        await action.set_takeoff_altitude(ALT_M)
        print("arming and taking off", flush=True)
        await action.arm()
        await action.takeoff()
        async for pos in telemetry.subscribe_position():
            if pos.relative_altitude_m >= ALT_M - 0.3:
                break
        start = (await telemetry.position_velocity_ned()).position
        down = start.down_m
        print(f"in air at {pos.relative_altitude_m:.2f} m", flush=True)

        # Stream a first setpoint (hold here), then switch to offboard.
        await offboard.set_position_ned(PositionNedYaw(start.north_m, start.east_m, down, 0.0))
        print("starting offboard", flush=True)
        await offboard.start()
        for n, e, yaw in SQUARE:
            await offboard.set_position_ned(PositionNedYaw(n, e, down, yaw))
            err = await wait_near(telemetry, n, e, down)
            print(f"reached N {n:.0f} E {e:.0f} D {down:.1f} (error {err:.2f} m)", flush=True)
        att = await telemetry.attitude_euler()
        print(f"heading {att.yaw_deg:.0f} deg", flush=True)
        print("stopping offboard (hold)", flush=True)
        await offboard.stop()

        print("landing", flush=True)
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
