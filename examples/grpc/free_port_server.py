"""Run mavsdk_server on a gRPC port the kernel picks, and hand back a connected mavsdk_grpc System.

`System()` + `connect()` starts the bundled mavsdk_server on gRPC port 50051. That is fine
for one script at a time, but two at once (two vehicles, parallel tests) would share the
port - gRPC sets SO_REUSEPORT, so the second server does not even fail, the kernel just
spreads the connections over both. `mavsdk_server -p 0` lets the kernel choose a free port
and prints it ("Server set to listen on 0.0.0.0:PORT") once it has discovered the vehicle;
we read that line and connect a System to that port (`System(mavsdk_server_address=...,
port=...)` is mavsdk_grpc's documented way to use a server started elsewhere).

    async with connected_system("udpin://0.0.0.0:14540") as drone:
        ...  # drone.action, drone.telemetry, ... as with System()
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib.resources
import re

from mavsdk_grpc import System

_PORT_LINE = re.compile(rb"Server set to listen on [^:\s]+:(\d+)")


async def _read_port(proc, lines: list) -> int:
    while True:
        line = await proc.stdout.readline()
        if not line:
            raise RuntimeError("mavsdk_server exited: " + b" | ".join(lines[-5:]).decode(errors="replace"))
        lines.append(line.strip())
        m = _PORT_LINE.search(line)
        if m:
            return int(m.group(1))


async def _drain(proc) -> None:
    while await proc.stdout.readline():
        pass


@contextlib.asynccontextmanager
async def connected_system(url: str, timeout_s: float = 30.0):
    """A mavsdk_grpc System connected to the vehicle at `url`, through a private mavsdk_server."""
    exe = importlib.resources.files("mavsdk_grpc.bin") / "mavsdk_server"
    with importlib.resources.as_file(exe) as path:
        proc = await asyncio.create_subprocess_exec(str(path), "-p", "0", url, stdin=asyncio.subprocess.DEVNULL,
                                                    stdout=asyncio.subprocess.PIPE,
                                                    stderr=asyncio.subprocess.STDOUT)
    drain = None
    try:
        lines: list = []
        try:
            port = await asyncio.wait_for(_read_port(proc, lines), timeout_s)
        except asyncio.TimeoutError:
            raise RuntimeError(f"no vehicle discovered on {url} within {timeout_s:.0f} s") from None
        drain = asyncio.ensure_future(_drain(proc))  # keep the pipe from filling up
        drone = System(mavsdk_server_address="127.0.0.1", port=port)
        await drone.connect()
        async for state in drone.core.connection_state():
            if state.is_connected:
                break
        yield drone
    finally:
        if proc.returncode is None:
            proc.kill()
        await proc.wait()
        if drain is not None:
            drain.cancel()
