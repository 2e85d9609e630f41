#!/usr/bin/env python3
"""Inject a GPS failure in flight and watch the failsafe land the vehicle (mavsdk native binding).

    python examples/native/failure.py [URL]   # default udpin://0.0.0.0:14540

MAVSDK's failure plugin sends MAV_CMD_INJECT_FAILURE, which PX4 (and fcuemu) refuse while
SYS_FAILURE_EN is 0: the script sees that, enables it, sees a pair fcuemu does not model refused as
unsupported, then takes off, turns the GPS off, waits for the position-loss failsafe to land the
vehicle, and turns the GPS back on. Exits 0 on success, 1 on failure.
"""

import asyncio
import sys
import time

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.failure import FailureAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.failure import FailureError, FailureType, FailureUnit
from mavsdk.plugins.telemetry import FlightMode

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
ALT_M = 5.0
TIMEOUT_S = 120.0


async def _wait_text(stream, start: str) -> str:
    async for t in stream:
        if t.text.startswith(start):
            return t.text


async def _refused(failure, unit, ftype) -> str:
    try:
        await failure.inject(unit, ftype, 0)
    except FailureError as e:
        return str(e)
    raise RuntimeError(f"{unit} {ftype} was accepted")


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
        failure, param = FailureAsync(system), ParamAsync(system)
        async for health in telemetry.subscribe_health():
            if health.is_global_position_ok and health.is_home_position_ok and health.is_armable:
                break
        print(f"connect-to-armable {time.monotonic() - t0:.2f} s", flush=True)

        if await param.get_param_int("SYS_FAILURE_EN") == 0:
            why = await _refused(failure, FailureUnit.SENSOR_GPS, FailureType.OFF)
            print(f"refused while SYS_FAILURE_EN is 0: {why.split(';')[0]}", flush=True)
        await param.set_param_int("SYS_FAILURE_EN", 1)
        failure = FailureAsync(system)  # a plugin reads SYS_FAILURE_EN when it is made
        why = await _refused(failure, FailureUnit.SENSOR_AIRSPEED, FailureType.OFF)
        print(f"airspeed off (not modelled) refused: {why.split(';')[0]}", flush=True)

        await action.set_takeoff_altitude(ALT_M)
        await action.arm()
        await action.takeoff()
        async for mode in telemetry.subscribe_flight_mode():
            if mode == FlightMode.HOLD:
                break
        print("in air; turning the GPS off", flush=True)
        texts = asyncio.ensure_future(_wait_text(telemetry.subscribe_status_text(), "Failsafe"))
        await failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0)
        print("GPS off injected", flush=True)
        print(f"vehicle says: {await texts}", flush=True)
        async for mode in telemetry.subscribe_flight_mode():
            if mode == FlightMode.LAND:
                break
        print("landing without GPS", flush=True)
        async for armed in telemetry.subscribe_armed():
            if not armed:
                break
        print("landed and disarmed", flush=True)
        await failure.inject(FailureUnit.SENSOR_GPS, FailureType.OK, 0)
        async for health in telemetry.subscribe_health():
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
