#!/usr/bin/env python3
"""Offboard velocity control: NED velocity, then body velocity with a yaw rate (mavsdk-grpc).

    python examples/grpc/offboard_velocity.py [URL]   # default udpin://0.0.0.0:14540

The same flow as examples/native/offboard_velocity.py; run the vehicle at --speed 5 or less.
Exits 0 on success, 1 on failure.
"""

import asyncio
import math
import sys
import time

from mavsdk_grpc.offboard import VelocityBodyYawspeed, VelocityNedYaw

from free_port_server import connected_system

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
ALT_M = 5.0
TIMEOUT_S = 150.0


def wrap180(a):
    return (a + 180.0) % 360.0 - 180.0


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
        print(f"in air at {pos.relative_altitude_m:.2f} m", flush=True)

        await drone.offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))
        print("starting offboard", flush=True)
        await drone.offboard.start()

        await drone.offboard.set_velocity_ned(VelocityNedYaw(2.0, 0.0, 0.0, 0.0))
        best = 0.0
        async for pv in drone.telemetry.position_velocity_ned():
            best = max(best, pv.velocity.north_m_s)
            if pv.position.north_m - start.north_m >= 10.0:
                break
        print(f"10 m north at up to {best:.2f} m/s (setpoint 2.0)", flush=True)
        if not 1.6 < best < 2.6:
            raise RuntimeError(f"north velocity {best:.2f} m/s did not track 2.0 m/s")

        async for att in drone.telemetry.attitude_euler():
            yaw0 = att.yaw_deg
            break
        await drone.offboard.set_velocity_body(VelocityBodyYawspeed(1.5, 0.0, 0.0, 30.0))
        async for att in drone.telemetry.attitude_euler():
            if abs(wrap180(att.yaw_deg - yaw0)) >= 90.0:
                break
        print(f"turned from {yaw0:.0f} to {att.yaw_deg:.0f} deg flying forward", flush=True)

        await drone.offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, att.yaw_deg))
        async for pv in drone.telemetry.position_velocity_ned():
            v = pv.velocity
            if math.sqrt(v.north_m_s ** 2 + v.east_m_s ** 2 + v.down_m_s ** 2) < 0.2:
                break
        print("stopped", flush=True)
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
