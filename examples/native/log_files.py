#!/usr/bin/env python3
"""Download the newest flight log (ULog) over the MAVLink log protocol (mavsdk native binding).

    python examples/native/log_files.py [URL] [OUT_DIR]   # default udpin://0.0.0.0:14540, the current directory

Arms and disarms once, so there is at least one log (a vehicle logs from arming to
disarming), lists the logs, downloads the newest and checks it is a ULog (with pyulog,
when installed, it also reads its topics). Exits 0 on success, 1 on failure.
"""

import asyncio
import os
import sys
import time

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.log_files import LogFilesAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
OUT_DIR = sys.argv[2] if len(sys.argv) > 2 else "."
TIMEOUT_S = 120.0


async def run() -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(URL)
        print(f"waiting for a vehicle on {URL} ...", flush=True)
        system = await mavsdk.first_autopilot(timeout_s=30.0)
        if system is None:
            raise RuntimeError("no autopilot found")
        tel, action, logs = TelemetryAsync(system), ActionAsync(system), LogFilesAsync(system)
        async for h in tel.subscribe_health():
            if h.is_armable:
                break
        await action.arm()
        print("armed: the vehicle logs", flush=True)
        await asyncio.sleep(1.0)
        await action.disarm()
        async for armed in tel.subscribe_armed():
            if not armed:
                break
        print("disarmed: the log is closed", flush=True)

        entries = await logs.get_entries()
        print(f"{len(entries)} logs on the vehicle", flush=True)
        for e in entries[-3:]:
            print(f"  log {e.id}: {e.date}, {e.size_bytes} bytes", flush=True)
        newest = entries[-1]
        path = os.path.join(OUT_DIR, f"log-{newest.id}-{int(time.time())}.ulg")
        t0 = time.monotonic()
        async for _, progress in logs.download_log_file(newest, path):
            pass
        wall = time.monotonic() - t0
        size = os.path.getsize(path)
        print(f"downloaded log {newest.id}: {size} bytes in {wall:.2f} s to {path}", flush=True)
        with open(path, "rb") as f:
            if f.read(7) != b"ULog\x01\x12\x35":
                raise RuntimeError("the download is not a ULog file")
        if size != newest.size_bytes:
            raise RuntimeError(f"size {size} != listed {newest.size_bytes}")
        try:
            from pyulog import ULog
        except ImportError:
            print("(pyulog not installed: topics not checked)", flush=True)
            return
        topics = sorted({d.name for d in ULog(path).data_list})
        print(f"ULog topics: {', '.join(topics)}", flush=True)
        if "vehicle_attitude" not in topics:
            raise RuntimeError("no vehicle_attitude in the log")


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
