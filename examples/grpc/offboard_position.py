#!/usr/bin/env python3
"""Offboard position control: take off, fly a square of NED position setpoints, land (mavsdk-grpc).

    python examples/grpc/offboard_position.py [URL]   # default udpin://0.0.0.0:14540

The same flow as examples/native/offboard_position.py; run the vehicle at --speed 5 or
less (setpoints stream at 20 Hz wall clock, COM_OF_LOSS_T counts vehicle time).
Exits 0 on success, 1 on failure.
"""

import asyncio
import math
import sys
import time

from mavsdk_grpc.offboard import PositionNedYaw

from free_port_server import connected_system

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
ALT_M = 5.0
SQUARE = [(8.0, 0.0, 0.0), (8.0, 8.0, 90.0), (0.0, 8.0, 180.0), (0.0, 0.0, 270.0)]
TOLERANCE_M = 0.5
TIMEOUT_S = 150.0


async def wait_near(drone, n, e, d):
    async for pv in drone.telemetry.position_velocity_ned():
        p = pv.position
        err = math.sqrt((p.north_m - n) ** 2 + (p.east_m - e) ** 2 + (p.down_m - d) ** 2)
        if err < TOLERANCE_M:
            return err


async def run() -> None:
    t0 = time.monotonic()
    print(f"waiting for a vehicle on {URL} ...", flush=True)
    async with connected_system(URL) as drone:
        async for health in drone.telemetry.health():
            if health.is_armable and health.is_local_position_ok:
                break
        print(f"connect-to-armable {time.monotonic() - t0:.2f} s", flush=True)

        await drone.action.set_takeoff_altitude(ALT_M)
        print("arming and taking off", flush=True)
        await drone.action.arm()
        await drone.action.takeoff()
        async for pos in drone.telemetry.position():
            if pos.relative_altitude_m >= ALT_M - 0.3:
                break
        async for pv in drone.telemetry.position_velocity_ned():
            start = pv.position
            break
        down = start.down_m
        print(f"in air at {pos.relative_altitude_m:.2f} m", flush=True)

        await drone.offboard.set_position_ned(PositionNedYaw(start.north_m, start.east_m, down, 0.0))
        print("starting offboard", flush=True)
        await drone.offboard.start()
        for n, e, yaw in SQUARE:
            await drone.offboard.set_position_ned(PositionNedYaw(n, e, down, yaw))
            err = await wait_near(drone, n, e, down)
            print(f"reached N {n:.0f} E {e:.0f} D {down:.1f} (error {err:.2f} m)", flush=True)
        async for att in drone.telemetry.attitude_euler():
            break
        print(f"heading {att.yaw_deg:.0f} deg", flush=True)
        print("stopping offboard (hold)", flush=True)
        await drone.offboard.stop()

        print("landing", flush=True)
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
