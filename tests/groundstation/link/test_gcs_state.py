"""The vehicle-state model: folding messages into a snapshot; STATUSTEXT chunks; geometry helpers."""

import math

from pymavlink.dialects.v20 import common as m

from fcuemu.groundstation.link.state import VehicleState, distance_m, offset_latlon

MAV = m.MAVLink(None, srcSystem=1, srcComponent=1)


def roundtrip(msg):
    """Pack and parse, so the message is what a link delivers."""
    return MAV.parse_buffer(msg.pack(MAV))[0]


def test_gcs_state_snapshot_from_telemetry():
    s = VehicleState(1)
    s.update(roundtrip(m.MAVLink_heartbeat_message(2, 12, 1 | 128, (4 << 16) | (3 << 24), 4, 3)), 1.0)
    s.update(roundtrip(m.MAVLink_global_position_int_message(1000, 473977420, 85455940, 498000, 10000,
                                                             300, -400, -50, 9000)), 1.1)
    s.update(roundtrip(m.MAVLink_attitude_message(1000, math.radians(5), math.radians(-2), math.radians(90),
                                                  0, 0, 0)), 1.1)
    s.update(roundtrip(m.MAVLink_extended_sys_state_message(0, 2)), 1.2)
    s.update(roundtrip(m.MAVLink_sys_status_message(0x10000000 | 0x7, 0x10000000 | 0x7, 0x10000000 | 0x3, 120,
                                                    12600, 150, 87, 0, 0, 0, 0, 0, 0)), 1.2)
    s.update(roundtrip(m.MAVLink_mission_current_message(2, 5, 3, 1)), 1.3)
    s.update(roundtrip(m.MAVLink_home_position_message(473977420, 85455940, 488000, 0, 0, 0, [1, 0, 0, 0],
                                                       0, 0, 0)), 1.3)
    snap = s.snapshot(now=1.5)
    assert snap["mode"] == "AUTO.LOITER" and snap["armed"] is True and snap["autopilot"] == "PX4"
    assert snap["alt"] == 10.0 and snap["alt_amsl"] == 498.0 and snap["heading"] == 90.0
    assert abs(snap["groundspeed"] - 5.0) < 1e-9 and abs(snap["climb"] - 0.5) < 1e-9
    assert abs(snap["roll"] - 5) < 1e-4 and abs(snap["yaw"] - 90) < 1e-4
    assert snap["landed_state"] == "IN_AIR" and snap["in_air"] is True and snap["landed"] is False
    assert snap["prearm_ok"] is True and snap["sensors_unhealthy"] == ["mag"]
    assert snap["voltage"] == 12.6 and snap["battery_pct"] == 87.0
    assert snap["mission_seq"] == 2 and snap["mission_total"] == 5 and snap["mission_state"] == "ACTIVE"
    assert snap["home_dist"] < 0.01 and snap["heartbeat_age_s"] == 0.5


def test_gcs_statustext_chunks_are_joined():
    s = VehicleState(1)
    text = "Arming denied: " + "x" * 60 + " end"
    chunks = [text[i:i + 50] for i in range(0, len(text), 50)]
    done = None
    for k, c in enumerate(chunks):
        done = s.update(roundtrip(m.MAVLink_statustext_message(3, c.encode(), 7, k)), 2.0)
    assert done is not None and done.text == text and done.severity_name == "ERROR"
    single = s.update(roundtrip(m.MAVLink_statustext_message(6, b"Ready for takeoff!", 0, 0)), 2.1)
    assert single.text == "Ready for takeoff!" and s.text_count == 2


def test_gcs_geometry_helpers():
    lat, lon = offset_latlon(47.0, 8.0, 100.0, 50.0)
    assert abs(distance_m(47.0, 8.0, lat, lon) - math.hypot(100, 50)) < 0.05
