#!/usr/bin/env python3
"""Run commands in the vehicle's MAVLink shell (nsh) and print what they answer (mavsdk-grpc binding).

    python examples/native/shell.py [URL] [COMMAND ...]   # default udpin://0.0.0.0:14540

Without commands runs `ver all`, `param show MPC_XY_VEL*`, `listener vehicle_attitude`,
`commander status` and `top`. Exits 0 when every command answered, 1 otherwise.
"""

import asyncio
import sys

from mavsdk_grpc.shell import Device

from free_port_server import connected_system

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
COMMANDS = sys.argv[2:] or ["ver all", "param show MPC_XY_VEL*", "listener vehicle_attitude", "commander status",
                            "top"]
TIMEOUT_S = 60.0


async def run() -> None:
    print(f"waiting for a vehicle on {URL} ...", flush=True)
    async with connected_system(URL) as drone:
        shell = drone.shell
        received = asyncio.Queue()

        async def reader():
            async for r in shell.receive():
                await received.put(r.data)
        task = asyncio.ensure_future(reader())
        await asyncio.sleep(0.2)  # subscribed before the first command: the vehicle answers only then
        try:
            for command in COMMANDS:
                await shell.send(command, Device.SHELL)
                text = ""
                while not text.rstrip().endswith("nsh>") or command not in text:
                    text += await asyncio.wait_for(received.get(), 10.0)
                print(text.strip(), flush=True)
        finally:
            task.cancel()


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
