"""Command protocol edges against a real vehicle (fcu/mavlink/commands.py, vehicle.py).

Acks go to the sender with the command id; unknown commands are UNSUPPORTED; commands
the state forbids are DENIED / TEMPORARILY_REJECTED with a STATUSTEXT why; a
retransmission (confirmation > 0) gets the first copy's result without running it
again; REQUEST_MESSAGE / SET_MESSAGE_INTERVAL / GET_MESSAGE_INTERVAL for every stream;
AUTOPILOT_VERSION capabilities; TIMESYNC and PING; COMMAND_INT; the PX4 identity.
"""

import math
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from protocol_link import Link, m  # noqa: E402

from fcuemu.fcu.mavlink.streams import MSG_IDS  # noqa: E402

ACCEPTED, TEMP, DENIED, UNSUPPORTED = (m.MAV_RESULT_ACCEPTED, m.MAV_RESULT_TEMPORARILY_REJECTED, m.MAV_RESULT_DENIED,
                                       m.MAV_RESULT_UNSUPPORTED)
AUTO, LOITER, MISSION, RTL, LAND, OFFBOARD = 4, 3, 4, 5, 6, 6


def test_identity_acks_and_refusals_on_the_ground(vehicle_factory):
    v = vehicle_factory(speed=2.0)
    link = Link(v.link_port("extra0"))
    hb = link.expect("HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1)
    assert (hb.type, hb.autopilot) == (m.MAV_TYPE_QUADROTOR, m.MAV_AUTOPILOT_PX4)
    assert hb.base_mode & m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert hb.custom_mode == (AUTO << 16) | (LOITER << 24)  # PX4 SITL boots in Hold
    assert hb.get_srcSystem() == v.sysid

    ack = link.command(4242)
    assert ack.result == UNSUPPORTED and (ack.target_system, ack.target_component) == (255, 190)
    assert ack.get_srcSystem() == v.sysid and ack.get_srcComponent() == 1

    # Before the checks pass and with no mission / setpoints: refusals, each with a reason.
    assert link.command(m.MAV_CMD_NAV_TAKEOFF).result == TEMP
    link.text("Takeoff denied")
    assert link.command(m.MAV_CMD_NAV_LAND).result == TEMP
    link.text("Land denied")
    assert link.command(m.MAV_CMD_NAV_RETURN_TO_LAUNCH).result == TEMP
    assert link.set_mode(AUTO, MISSION).result == TEMP
    link.text("no mission uploaded")
    assert link.set_mode(OFFBOARD).result == TEMP
    link.text("setpoint stream")
    assert link.set_mode(AUTO, 9).result == UNSUPPORTED
    assert link.command(m.MAV_CMD_DO_SET_MODE, 0, 4, 3).result == DENIED  # not a PX4 custom mode
    assert link.command(m.MAV_CMD_MISSION_START).result == TEMP
    assert link.command_int(m.MAV_CMD_DO_REPOSITION, m.MAV_FRAME_GLOBAL_INT, x=473977420, y=85455940,
                            z=500.0).result == TEMP
    assert link.command(m.MAV_CMD_DO_CHANGE_SPEED, 2, 3.0).result == DENIED  # climb speed: not supported

    # Retransmission: the cached answer, not a second execution. The first copy of takeoff
    # was refused (disarmed); after arming, a retransmit of that same takeoff is still refused.
    link.wait_armable()
    assert link.command(m.MAV_CMD_NAV_TAKEOFF).result == TEMP
    assert link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == ACCEPTED
    assert link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1, confirmation=1).result == ACCEPTED
    assert link.command(m.MAV_CMD_NAV_TAKEOFF, confirmation=1).result == TEMP
    hb = link.expect("HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1 and h.base_mode & 128)
    assert hb.custom_mode == (AUTO << 16) | (LOITER << 24), "the retransmitted takeoff ran"
    assert sum("Armed" in t for t in link.texts) == 1, link.texts
    assert link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == ACCEPTED
    link.expect("HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1 and not h.base_mode & 128)


def test_flight_commands_int_and_force_disarm(vehicle_factory):
    v = vehicle_factory(speed=5.0)
    link = Link(v.link_port("extra0"))
    link.wait_armable()
    home = link.expect("HOME_POSITION")
    link.param_set("MIS_TAKEOFF_ALT", 4.0, m.MAV_PARAM_TYPE_REAL32)
    link.expect("PARAM_VALUE", cond=lambda p: p.param_id == "MIS_TAKEOFF_ALT")
    assert link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == ACCEPTED
    assert link.command(m.MAV_CMD_NAV_TAKEOFF).result == ACCEPTED
    link.expect("EXTENDED_SYS_STATE", 10.0, lambda s: s.landed_state == m.MAV_LANDED_STATE_TAKEOFF)
    link.expect("GLOBAL_POSITION_INT", 20.0, lambda g: g.relative_alt > 3700)
    link.expect("EXTENDED_SYS_STATE", 10.0, lambda s: s.landed_state == m.MAV_LANDED_STATE_IN_AIR)
    assert link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == DENIED
    link.text("Disarming denied")
    # DO_REPOSITION as COMMAND_INT (as MAVSDK's goto_location): 5 m north, AMSL altitude.
    lat = home.latitude + int(5.0 / 111_320.0 * 1e7)
    alt_amsl = home.altitude / 1000.0 + 6.0
    assert link.command_int(m.MAV_CMD_DO_REPOSITION, m.MAV_FRAME_GLOBAL_INT, p4=0.0, x=lat, y=home.longitude,
                            z=alt_amsl).result == ACCEPTED
    pos = link.expect("LOCAL_POSITION_NED", 30.0, lambda p: abs(p.x - 5.0) < 0.5 and abs(-p.z - 6.0) < 0.5,
                      "LOCAL_POSITION_NED at the reposition target")
    assert math.hypot(pos.vx, pos.vy) < 1.5
    # DO_REPOSITION as COMMAND_LONG is refused (PX4 wants COMMAND_INT for positions).
    assert link.command(m.MAV_CMD_DO_REPOSITION, -1, 1, 0, 0, 47.4, 8.5, 500).result == DENIED
    # Kill in the air: forced disarm (21196).
    assert link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196).result == ACCEPTED
    link.expect("HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1 and not h.base_mode & 128)


def test_message_requests_intervals_and_services(vehicle_factory):
    v = vehicle_factory(speed=1.0)
    link = Link(v.link_port("extra0"))
    link.wait_armable()
    # REQUEST_MESSAGE works for every message the vehicle can send; one that describes a state the
    # vehicle is not in (an orbit) or a sensor it has not (a range sensor: none without a world) is
    # refused for now (TEMPORARILY_REJECTED).
    for name, msg_id in sorted(MSG_IDS.items()):
        if name in ("ORBIT_EXECUTION_STATUS", "DISTANCE_SENSOR", "OBSTACLE_DISTANCE"):
            assert link.request(msg_id, "none")[0].result == TEMP
            continue
        ack, msg = link.request(msg_id, name)
        assert ack.result == ACCEPTED and msg is not None, name
    ack, av = link.request(m.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION")
    assert av.flight_sw_version >> 24 == 1  # PX4 v1.x
    for cap in (m.MAV_PROTOCOL_CAPABILITY_MISSION_INT, m.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
                m.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE, m.MAV_PROTOCOL_CAPABILITY_MAVLINK2,
                m.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED,
                m.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET):
        assert av.capabilities & cap, cap
    assert av.capabilities & m.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    assert av.capabilities & m.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    link.mav.command_long_send(link.target, 1, m.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 0, 1, 0, 0, 0, 0, 0, 0)
    link.expect("AUTOPILOT_VERSION")
    assert link.request(12345, "none")[0].result == UNSUPPORTED

    # SET_MESSAGE_INTERVAL: switch on a stream that is off by default, read it back, switch it off.
    aos = m.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS
    assert link.recv("ACTUATOR_OUTPUT_STATUS", 1.0) is None
    assert link.command(m.MAV_CMD_SET_MESSAGE_INTERVAL, aos, 50_000).result == ACCEPTED
    t0 = time.monotonic()
    n = 0
    while time.monotonic() - t0 < 1.0:
        if link.recv("ACTUATOR_OUTPUT_STATUS", 0.5) is not None:
            n += 1
    assert 10 <= n <= 30, f"{n} ACTUATOR_OUTPUT_STATUS in 1 s at 20 Hz (speed 1)"
    link.mav.command_long_send(link.target, 1, m.MAV_CMD_GET_MESSAGE_INTERVAL, 0, aos, 0, 0, 0, 0, 0, 0)
    assert link.expect("MESSAGE_INTERVAL", cond=lambda i: i.message_id == aos).interval_us == 50_000
    assert link.command(m.MAV_CMD_SET_MESSAGE_INTERVAL, aos, -1).result == ACCEPTED
    link.recv("ACTUATOR_OUTPUT_STATUS", 0.2)
    assert link.recv("ACTUATOR_OUTPUT_STATUS", 0.5) is None
    assert link.command(m.MAV_CMD_SET_MESSAGE_INTERVAL, 12345, 1e5).result == UNSUPPORTED

    # TIMESYNC and PING are answered.
    link.mav.timesync_send(0, 123456789)
    ts = link.expect("TIMESYNC", cond=lambda t: t.ts1 == 123456789)
    assert ts.tc1 > 0
    link.mav.ping_send(42, 7, 0, 0)
    p = link.expect("PING", cond=lambda p: p.seq == 7)
    assert (p.target_system, p.target_component, p.time_usec) == (255, 190, 42)


def test_several_clients_and_links_at_once(vehicle_factory):
    v = vehicle_factory(speed=1.0, mavlink=["udpin:127.0.0.1:0", "tcpin:127.0.0.1:0"])
    a = Link(v.link_port("extra0"), sysid=255, compid=190)
    b = Link(v.link_port("extra0"), sysid=250, compid=191)  # a second client on the same udpin endpoint
    tcp = mavutil_tcp(v.link_port("extra1"))
    # Each gets the acks addressed to it, both get telemetry.
    b.mav.command_long_send(b.target, 1, 4242, 0, 0, 0, 0, 0, 0, 0, 0)
    ack = a.command(4243)
    assert (ack.command, ack.target_system, ack.target_component) == (4243, 255, 190)
    ack_b = b.expect("COMMAND_ACK", cond=lambda k: k.command == 4242)
    assert (ack_b.target_system, ack_b.target_component) == (250, 191)
    assert b.param_read("RTL_RETURN_ALT").param_id == "RTL_RETURN_ALT"
    tcp.mav.param_request_read_send(v.sysid, 1, b"MPC_XY_VEL_MAX", -1)
    p = tcp.recv_match(type="PARAM_VALUE", blocking=True, timeout=5)
    assert p is not None and p.param_id == "MPC_XY_VEL_MAX", "tcpin link did not answer"
    tcp.close()


def mavutil_tcp(port):
    from protocol_link import mavutil

    c = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255, source_component=190)
    assert c.wait_heartbeat(timeout=10) is not None
    return c
