"""`fcuemu sitl --view`: the viewer as one more supervised child, on its own fcu endpoint.

The fcu gets an extra `udpin:127.0.0.1:0` MAVLink endpoint (the kernel picks the port, as for
tools.vehicle's time control), so the viewer never takes the ground station's or the API's
port; the viewer (`fcuemu view --connect`) follows that vehicle by its sysid.
"""

from __future__ import annotations

import os
import sys

VIEW_ENDPOINT = "udpin:127.0.0.1:0"


def check(mode: str) -> str | None:
    """What stops the viewer from starting (no rerun-sdk, no display), before any process starts."""
    from .rerun_view import ViewerMissing, import_rerun

    try:
        import_rerun()
    except ViewerMissing as e:
        return str(e)
    if mode == "window" and sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                                      or os.environ.get("WAYLAND_DISPLAY")):
        return "no display for the viewer window: use --view web (a browser)"
    return None


def add_endpoint(spec) -> str:
    """Give the fcu the viewer's endpoint; returns the fcu's name for that link."""
    spec.mavlink = list(spec.mavlink) + [VIEW_ENDPOINT]
    return f"extra{len(spec.mavlink) - 1}"


def view_argv(vehicle, link_name: str, mode: str) -> list[str]:
    port = vehicle.link_port(link_name)
    argv = [sys.executable, "-m", "fcuemu.tools.child", "view", "--connect", f"udpout:127.0.0.1:{port}",
            "--sysid", str(vehicle.sysid), "--airframe", vehicle.spec.airframe]
    return argv + (["--web"] if mode == "web" else [])


def start(group, vehicle, link_name: str, mode: str) -> None:
    group.spawn("view", view_argv(vehicle, link_name, mode))
