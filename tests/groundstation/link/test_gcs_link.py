"""The link against a fake vehicle: discovery, the vehicle's state, a vehicle that goes silent."""

import pytest

from fcuemu.groundstation.link import waiting
from fcuemu.groundstation.link.errors import VehicleLost


def test_gcs_discovery_and_state(gcs_link):
    v, link = gcs_link()
    assert link.target == v.sysid
    snap = link.snapshot()
    assert snap["mode"] == "AUTO.LOITER" and snap["autopilot"] == "PX4"


def test_gcs_vehicle_lost_is_reported(gcs_link, monkeypatch):
    v, link = gcs_link()
    monkeypatch.setattr(waiting, "VEHICLE_LOST_S", 0.3)
    v.heartbeats = False
    with pytest.raises(VehicleLost, match="no heartbeat"):
        link.wait_for(lambda: False, 3.0)
