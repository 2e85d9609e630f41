"""Geofence and rally points on the wire: gcs uploads and downloads them from .plan files, the vehicle
reports the fence in SYS_STATUS and FENCE_STATUS, and a breach shows there (pymavlink client)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

from .protocol_link import Link, m

EARTH_R = 6371000.0


def _offset(lat, lon, n, e):
    return [lat + math.degrees(n / EARTH_R), lon + math.degrees(e / (EARTH_R * math.cos(math.radians(lat))))]


def _gcs(port, *args, tmp):
    env = {k: v for k, v in os.environ.items() if not k.startswith("GCS_")}
    env["GCS_LOG_DIR"] = str(tmp / "logs")
    p = subprocess.run([sys.executable, "-m", "fcuemu.groundstation", "--connect", f"udpout:127.0.0.1:{port}",
                        "--connect-timeout", "15", "--json", *args], capture_output=True, text=True, timeout=60,
                       env=env)
    return p.returncode, json.loads(p.stdout) if p.stdout.strip() else None, p.stderr


def test_fence_and_rally_from_a_plan_file_and_the_fence_in_the_vehicles_status(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=4.0)
    port = v.link_port("extra0")
    lat, lon, _ = v.spec.home
    plan = {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
            "mission": {"items": [], "plannedHomePosition": [lat, lon, 0], "version": 2},
            "geoFence": {"version": 2, "polygons": [
                {"inclusion": True, "version": 1,
                 "polygon": [_offset(lat, lon, n, e) for n, e in ((-30, -30), (-30, 30), (30, 30), (30, -30))]}],
                "circles": [{"inclusion": False, "version": 1,
                             "circle": {"center": _offset(lat, lon, 0, 15), "radius": 5.0}}]},
            "rallyPoints": {"version": 2, "points": [_offset(lat, lon, 20, 20) + [3.0]]}}
    path = tmp_path / "site.plan"
    path.write_text(json.dumps(plan))
    rc, doc, err = _gcs(port, "fence", "upload", str(path), tmp=tmp_path)
    assert rc == 0 and doc["count"] == 5, err
    rc, doc, err = _gcs(port, "rally", "upload", str(path), tmp=tmp_path)
    assert rc == 0 and doc["count"] == 1, err
    back = tmp_path / "back.plan"
    rc, doc, err = _gcs(port, "fence", "download", str(back), tmp=tmp_path)
    assert rc == 0, err
    fence = json.loads(back.read_text())["geoFence"]
    assert len(fence["polygons"]) == 1 and len(fence["polygons"][0]["polygon"]) == 4
    assert fence["circles"][0]["inclusion"] is False and fence["circles"][0]["circle"]["radius"] == 5.0
    rc, doc, err = _gcs(port, "rally", "download", tmp=tmp_path)
    assert rc == 0 and doc["count"] == 1 and abs(doc["rally"]["points"][0][2] - 3.0) < 1e-6, err

    link = Link(port)
    st = link.expect("SYS_STATUS", cond=lambda s: s.onboard_control_sensors_present & m.MAV_SYS_STATUS_GEOFENCE)
    assert st.onboard_control_sensors_enabled & m.MAV_SYS_STATUS_GEOFENCE  # GF_ACTION 2 (Hold): enforced
    assert st.onboard_control_sensors_health & m.MAV_SYS_STATUS_GEOFENCE  # inside
    fs = link.expect("FENCE_STATUS")
    assert fs.breach_status == 0 and fs.breach_count == 0
    # A 10 m limit and home moved 60 m away: the vehicle now stands outside, and says so.
    link.mav.param_set_send(link.target, 1, b"GF_MAX_HOR_DIST", 10.0, m.MAV_PARAM_TYPE_REAL32)
    assert link.expect("PARAM_VALUE", cond=lambda p: p.param_id == "GF_MAX_HOR_DIST").param_value == 10.0
    assert link.command(m.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, *_offset(lat, lon, 60, 0), v.spec.home[2]).result == 0
    fs = link.expect("FENCE_STATUS", cond=lambda f: f.breach_status == 1, timeout=20.0)
    assert fs.breach_type == m.FENCE_BREACH_BOUNDARY and fs.breach_count == 1
    st = link.expect("SYS_STATUS", cond=lambda s: not s.onboard_control_sensors_health & m.MAV_SYS_STATUS_GEOFENCE)
    link.text("Geofence breached: maximum distance from home")
    assert link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1).result != m.MAV_RESULT_ACCEPTED
    link.text("vehicle outside the geofence")
    link.close()
    rc, doc, err = _gcs(port, "fence", "clear", tmp=tmp_path)
    assert rc == 0, err
    rc, doc, err = _gcs(port, "fence", "download", tmp=tmp_path)
    assert rc == 0 and doc["count"] == 0, err

