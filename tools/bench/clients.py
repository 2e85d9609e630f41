"""Client-side measurements for `fcuemu bench`: mavsdk connect-to-armable, mission upload time."""

from __future__ import annotations

import asyncio
import math
import time

from fcuemu.iolib.wire import API_BASE_PORT

from ..launcher import ProcessGroup
from ..vehicle_spec import VehicleSpec, start_vehicle


def mavsdk_connect_to_armable(connect_after_ready_s: float = 0.0, timeout_s: float = 30.0) -> dict:
    """Wall seconds to mavsdk's is_armable, from mavsdk's add_any_connection and from the launch.

    `connect_after_ready_s` > 0: the script connects to a vehicle that has been up this long (a
    script started against a running `fcuemu sitl`); 0: the script starts with the vehicle.
    Both phases are bound by the 1 Hz HEARTBEAT, as against PX4: MAVSDK discovers an autopilot
    on a HEARTBEAT and publishes health to its subscribers on each HEARTBEAT."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    group = ProcessGroup()
    t_launch = time.monotonic()
    try:
        v = start_vehicle(VehicleSpec(instance="auto", speed=1.0, gcs_link=False), group)
        t_ready = time.monotonic()
        if connect_after_ready_s > 0:
            time.sleep(max(0.0, t_ready + connect_after_ready_s - time.monotonic()))

        async def run():
            nonlocal t_connect
            cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
            async with Mavsdk(cfg) as m:
                t_connect = time.monotonic()
                await m.add_any_connection(f"udpin://0.0.0.0:{API_BASE_PORT + v.instance}")
                system = await m.first_autopilot(timeout_s=timeout_s)
                t_found = time.monotonic()
                async for h in TelemetryAsync(system).subscribe_health():
                    if h.is_armable and h.is_global_position_ok and h.is_home_position_ok:
                        return t_found, time.monotonic()

        t_connect = None
        t_found, t_armable = asyncio.run(asyncio.wait_for(run(), timeout_s))
    finally:
        group.stop()
    return {"from_connect_s": t_armable - t_connect, "from_launch_s": t_armable - t_launch,
            "from_discovery_s": t_armable - t_found, "processes_ready_s": t_ready - t_launch}


def mission_upload(items: int = 100) -> dict:
    """Wall seconds to upload an `items`-waypoint mission over UDP (pymavlink mission protocol client)."""
    from ..vehicle import SimVehicle

    lat0, lon0 = 47.397742, 8.545594
    rows = []
    for i in range(items):
        lat = lat0 + 1e-5 * math.cos(i * 0.3) * (1 + i * 0.01)
        lon = lon0 + 1e-5 * math.sin(i * 0.3) * (1 + i * 0.01)
        rows.append((i, 6, 16, 0.0, 0.0, 0.0, float("nan"), int(lat * 1e7), int(lon * 1e7), 10.0 + i % 5))
    with SimVehicle(speed=1.0, start_paused=False) as v:
        t0 = time.perf_counter()
        v.upload_mission(rows)
        return {"items": items, "upload_s": time.perf_counter() - t0}


def first_heartbeat(instance: int = 37) -> dict:
    """Wall seconds from launching `fcuemu sitl` to the first HEARTBEAT where PX4's API link sends."""
    import os
    import signal
    import socket
    import subprocess
    import sys

    from pymavlink.dialects.v20 import common as m

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", API_BASE_PORT + instance))
    sock.settimeout(10.0)
    parser = m.MAVLink(None)
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "fcuemu.tools.cli", "sitl", "--instance", str(instance),
                             "--state-dir", "none"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        while True:
            data = sock.recv(65535)
            msgs = parser.parse_buffer(data) or []
            if any(x.get_type() == "HEARTBEAT" for x in msgs):
                return {"first_heartbeat_s": time.monotonic() - t0}
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(10)
        sock.close()
