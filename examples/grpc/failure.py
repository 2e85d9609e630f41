#!/usr/bin/env python3
"""Inject a GPS failure in flight and watch the failsafe land the vehicle (mavsdk-grpc binding).

    python examples/grpc/failure.py [URL]   # default udpin://0.0.0.0:14540

The same flow as examples/native/failure.py, with SYS_FAILURE_EN set before the failure plugin's
first use (mavsdk_server reads it once). Exits 0 on success, 1 on failure.
"""

import asyncio
import sys
import time

from mavsdk_grpc.failure import FailureError, FailureType, FailureUnit
from mavsdk_grpc.telemetry import FlightMode

from free_port_server import connected_system

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
ALT_M = 5.0
TIMEOUT_S = 120.0


async def _wait_text(stream, start: str) -> str:
    async for t in stream:
        if t.text.startswith(start):
            return t.text


async def _refused(drone, unit, ftype) -> str:
    try:
        await drone.failure.inject(unit, ftype, 0)
    except FailureError as e:
        return str(e)
    raise RuntimeError(f"{unit} {ftype} was accepted")


async def run() -> None:
    t0 = time.monotonic()
    print(f"waiting for a vehicle on {URL} ...", flush=True)
    async with connected_system(URL) as drone:
        async for health in drone.telemetry.health():
            if health.is_global_position_ok and health.is_home_position_ok and health.is_armable:
                break
        print(f"connect-to-armable {time.monotonic() - t0:.2f} s", flush=True)

        # mavsdk_server's failure plugin reads SYS_FAILURE_EN once, at its first use: enable it first
        # (examples/native/failure.py shows the refusal while it is 0).
        await drone.param.set_param_int("SYS_FAILURE_EN", 1)
        why = await _refused(drone, FailureUnit.SENSOR_AIRSPEED, FailureType.OFF)
        print(f"airspeed off (not modelled) refused: {why.split(';')[0]}", flush=True)

        await drone.action.set_takeoff_altitude(ALT_M)
        await drone.action.arm()
        await drone.action.takeoff()
        async for mode in drone.telemetry.flight_mode():
            if mode == FlightMode.HOLD:
                break
        print("in air; turning the GPS off", flush=True)
        texts = asyncio.ensure_future(_wait_text(drone.telemetry.status_text(), "Failsafe"))
        await drone.failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0)
        print("GPS off injected", flush=True)
        print(f"vehicle says: {await texts}", flush=True)
        async for mode in drone.telemetry.flight_mode():
            if mode == FlightMode.LAND:
                break
        print("landing without GPS", flush=True)
        async for armed in drone.telemetry.armed():
            if not armed:
                break
        print("landed and disarmed", flush=True)
        await drone.failure.inject(FailureUnit.SENSOR_GPS, FailureType.OK, 0)
        async for health in drone.telemetry.health():
            if health.is_global_position_ok:
                break
        print("GPS restored: global position ok again", flush=True)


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
