#!/usr/bin/env python3
"""Read, write and list parameters with PX4 names (mavsdk native binding).

    python examples/native/params.py [URL]   # default udpin://0.0.0.0:14540

Sets a float (MIS_TAKEOFF_ALT) and an integer (NAV_DLL_ACT) parameter and reads them
back, shows that an out-of-range value is refused and leaves the value unchanged, lists
all parameters, and restores what it changed. Exits 0 on success, 1 on failure.
"""

import asyncio
import sys
import time

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.plugins.param import ParamError

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
TIMEOUT_S = 60.0


async def run() -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(URL)
        t0 = time.monotonic()
        print(f"waiting for a vehicle on {URL} ...", flush=True)
        system = await mavsdk.first_autopilot(timeout_s=30.0)
        if system is None:
            raise RuntimeError("no autopilot found")
        print(f"connected after {time.monotonic() - t0:.2f} s", flush=True)
        param = ParamAsync(system)

        alt0 = await param.get_param_float("MIS_TAKEOFF_ALT")
        print(f"MIS_TAKEOFF_ALT = {alt0}", flush=True)
        await param.set_param_float("MIS_TAKEOFF_ALT", 7.5)
        alt = await param.get_param_float("MIS_TAKEOFF_ALT")
        print(f"MIS_TAKEOFF_ALT set to 7.5, reads back {alt}", flush=True)
        if alt != 7.5:
            raise RuntimeError("float parameter did not read back")

        dll0 = await param.get_param_int("NAV_DLL_ACT")
        print(f"NAV_DLL_ACT = {dll0}", flush=True)
        await param.set_param_int("NAV_DLL_ACT", 2)
        dll = await param.get_param_int("NAV_DLL_ACT")
        print(f"NAV_DLL_ACT set to 2, reads back {dll}", flush=True)
        if dll != 2:
            raise RuntimeError("int parameter did not read back")

        try:
            await param.set_param_float("MIS_TAKEOFF_ALT", -50.0)
        except ParamError as e:
            print(f"out-of-range set refused: {e.result.name}", flush=True)
        else:
            raise RuntimeError("out-of-range set was accepted")
        alt = await param.get_param_float("MIS_TAKEOFF_ALT")
        if alt != 7.5:
            raise RuntimeError(f"refused set changed the value to {alt}")
        print(f"MIS_TAKEOFF_ALT still {alt}", flush=True)

        all_params = await param.get_all_params()
        n = len(all_params.int_params) + len(all_params.float_params)
        print(f"{len(all_params.int_params)} int and {len(all_params.float_params)} float parameters", flush=True)
        names = {p.name for p in all_params.float_params} | {p.name for p in all_params.int_params}
        for name in ("MIS_TAKEOFF_ALT", "RTL_RETURN_ALT", "MPC_XY_VEL_MAX", "MC_ROLLRATE_P", "COM_DL_LOSS_T"):
            if name not in names:
                raise RuntimeError(f"{name} missing from the parameter list")
        if n < 50:
            raise RuntimeError(f"only {n} parameters listed")

        await param.set_param_float("MIS_TAKEOFF_ALT", alt0)
        await param.set_param_int("NAV_DLL_ACT", dll0)
        print("restored", flush=True)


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
