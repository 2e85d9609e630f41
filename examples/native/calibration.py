#!/usr/bin/env python3
"""Calibrate the gyro, accelerometer, magnetometer and level horizon as QGroundControl does (mavsdk native binding).

    python examples/native/calibration.py [URL]   # default udpin://0.0.0.0:14540

Runs each of MAVSDK's calibrations (MAV_CMD_PREFLIGHT_CALIBRATION and PX4's "[cal]"
progress texts), prints the instructions and progress, then reads the results back from
the CAL_* / SENS_BOARD_* parameters. On a real vehicle you turn it onto each side when
told; fcuemu's simulator does that by itself. Exits 0 on success, 1 on failure.
"""

import asyncio
import sys

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.calibration import CalibrationAsync
from mavsdk.asyncio.plugins.param import ParamAsync

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
TIMEOUT_S = 300.0


async def calibrate(name: str, steps) -> None:
    last = None
    async for _, progress in steps:
        if progress.has_status_text and progress.status_text != last:
            last = progress.status_text
            print(f"  {name}: {last}", flush=True)
        elif progress.has_progress:
            pct = int(progress.progress * 100)
            if pct % 25 == 0 and pct != last:
                last = pct
                print(f"  {name}: {pct} %", flush=True)
    print(f"{name} calibration done", flush=True)


async def run() -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(URL)
        print(f"waiting for a vehicle on {URL} ...", flush=True)
        system = await mavsdk.first_autopilot(timeout_s=30.0)
        if system is None:
            raise RuntimeError("no autopilot found")
        cal, param = CalibrationAsync(system), ParamAsync(system)
        await calibrate("gyro", cal.calibrate_gyro())
        await calibrate("accelerometer", cal.calibrate_accelerometer())
        await calibrate("magnetometer", cal.calibrate_magnetometer())
        await calibrate("level horizon", cal.calibrate_level_horizon())
        for prefix, names in (("CAL_GYRO0_", "XOFF YOFF ZOFF"), ("CAL_ACC0_", "XOFF YOFF ZOFF XSCALE YSCALE ZSCALE"),
                              ("CAL_MAG0_", "XOFF YOFF ZOFF"), ("SENS_BOARD_", "X_OFF Y_OFF")):
            values = [await param.get_param_float(prefix + n) for n in names.split()]
            print(f"{prefix}{{{','.join(names.split())}}} = " + ", ".join(f"{v:.5f}" for v in values), flush=True)
        for sensor in ("CAL_GYRO0_ID", "CAL_ACC0_ID", "CAL_MAG0_ID"):
            if await param.get_param_int(sensor) == 0:
                raise RuntimeError(f"{sensor} still 0: not calibrated")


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
