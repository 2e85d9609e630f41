"""Vehicle discovery: which systems on the link are vehicles, and which one to talk to.

A vehicle is a system whose HEARTBEAT names an autopilot and is not a GCS, a gimbal, an ADS-B
receiver, an onboard computer or a camera. `wait_vehicle` waits for the first one, then
listens DISCOVERY_EXTRA_S more for others: with several on the link (or traffic from another
system's component 1) and no sysid chosen, it raises NoVehicle listing them.
"""

from __future__ import annotations

import time

from pymavlink.dialects.v20 import common as mavlink

from .errors import NoVehicle
from .state import VehicleState

DISCOVERY_EXTRA_S = 0.3  # after the first vehicle, listen this long for others

_NOT_VEHICLES = (mavlink.MAV_TYPE_GCS, mavlink.MAV_TYPE_GIMBAL, mavlink.MAV_TYPE_ADSB,
                 mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_TYPE_CAMERA)


def is_vehicle_heartbeat(m) -> bool:
    if m.type in _NOT_VEHICLES:
        return False
    return m.autopilot != mavlink.MAV_AUTOPILOT_INVALID


def wait_vehicle(link, sysid: int | None, timeout: float) -> VehicleState:
    """The vehicle to talk to: `sysid`, or the only one on the link; made the link's target. Raises NoVehicle."""
    deadline = time.monotonic() + timeout
    if sysid is not None:
        ok = link.wait_for(lambda: sysid in link.vehicles, timeout, check_alive=False)
        if not ok:
            others = sorted(link.vehicles)
            extra = f" (heard: {', '.join(map(str, others))})" if others else ""
            raise NoVehicle(f"no vehicle with system id {sysid} on {link.url} within {timeout:g} s{extra}",
                            describe_vehicles(link))
        link.set_target(sysid)
        return link.vehicles[sysid]
    if not link.wait_for(lambda: bool(link.vehicles), timeout, check_alive=False):
        raise NoVehicle(f"no vehicle heard on {link.url} within {timeout:g} s (is it running and sending "
                        "to this address? a udpout: link needs the vehicle listening)")
    t_end = min(deadline, time.monotonic() + DISCOVERY_EXTRA_S)
    link.wait_for(lambda: False, max(0.0, t_end - time.monotonic()), check_alive=False)
    with link.cond:
        candidates = sorted(set(link.vehicles) | {s for s, t in link.traffic.items() if s != link.source_system})
    if len(candidates) > 1:
        # Give the others a moment to show their heartbeats, for a useful listing.
        link.wait_for(lambda: all(c in link.vehicles for c in candidates),
                      max(0.0, min(1.5, deadline - time.monotonic())), check_alive=False)
        raise NoVehicle(f"{len(candidates)} systems on {link.url}; choose one with --sysid",
                        describe_vehicles(link, candidates))
    link.set_target(candidates[0])
    return link.vehicles[link.target]


def describe_vehicles(link, sysids=None) -> list[dict]:
    with link.cond:
        out = []
        for s in sorted(sysids if sysids is not None else link.vehicles):
            v = link.vehicles.get(s)
            if v is None:
                out.append({"sysid": s})
                continue
            snap = v.snapshot(time.monotonic())
            out.append({k: snap.get(k) for k in ("sysid", "compid", "autopilot", "vehicle_type", "mode", "armed")})
        return out
