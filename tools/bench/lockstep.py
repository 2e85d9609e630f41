"""Lockstep, MIL and real-time measurements for `fcuemu bench` (each returns plain numbers)."""

from __future__ import annotations

import socket
import threading
import time

from fcuemu.iolib.wire import API_BASE_PORT

from ..scenario import load
from ..scenario.drivers import MilDriver
from ..scenario.runner import ScenarioRunner
from ..vehicle_spec import VehicleSpec


class _Listener:
    """A client listening where PX4's API link sends (127.0.0.1:API_BASE_PORT+i), counting what arrives."""

    def __init__(self, port: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.2)
        self.packets = self.bytes = 0
        self._stop = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self._stop:
            try:
                data = self.sock.recv(65535)
            except socket.timeout:
                continue
            except OSError:
                return
            self.packets += 1
            self.bytes += len(data)

    def close(self):
        self._stop = True
        self.thread.join(1.0)
        self.sock.close()


def lockstep_rtf(seconds: float = 60.0, link: str = "udp", instance: str = "auto") -> dict:
    """Vehicle seconds per wall second of a 60 s flight (takeoff, hover), as `fcuemu sitl --speed 0` runs it
    (no step logs), with the API link streaming its default telemetry to a listening client."""
    from pymavlink.dialects.v20 import common as m

    from ..vehicle import SimVehicle

    spec = VehicleSpec(instance=instance, speed=0.0, link=link, api_link=True, gcs_link=False, peer_timeout_s=5.0)
    listener = None
    with SimVehicle(spec) as v:
        try:
            listener = _Listener(API_BASE_PORT + v.running.instance)
            v.run_for(1.0)
            v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            v.command(m.MAV_CMD_NAV_TAKEOFF)
            t0 = time.perf_counter()
            v.run_to(int(seconds * 1e6))
            wall = time.perf_counter() - t0
            pkts, nbytes = listener.packets, listener.bytes
        finally:
            if listener is not None:
                listener.close()
    flown = seconds - 1.0
    return {"rtf": flown / wall, "wall_s": wall, "api_packets": pkts, "api_bytes": nbytes}


def mil_rtf(seconds: float = 60.0) -> dict:
    sc = load("hover", duration_s=seconds)
    t0 = time.perf_counter()
    ScenarioRunner(sc, MilDriver(sc)).run()
    wall = time.perf_counter() - t0
    return {"rtf": seconds / wall, "wall_s": wall}


def realtime_jitter(seconds: float = 60.0) -> dict:
    """Period jitter of the fcu's real-time loop at 250 Hz against a free-running sim."""
    from ..launcher import ProcessGroup
    from ..vehicle_spec import start_vehicle

    group = ProcessGroup()
    try:
        start_vehicle(VehicleSpec(instance="auto", speed=1.0, realtime=True, duration_s=seconds,
                                  api_link=False, gcs_link=False), group)
        group.children["sim"].proc.wait(timeout=seconds + 30)
    finally:
        group.stop()
        for c in group.children.values():
            c.proc.wait()
        time.sleep(0.1)
    s = group.children["fcu"].summary or {}
    return s.get("period_jitter", {})
