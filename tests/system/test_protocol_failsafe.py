"""Link failsafes and setpoint streams for real, at the pymavlink level.

GCS data-link loss (COM_DL_LOSS_T, NAV_DLL_ACT) and offboard-setpoint loss
(COM_OF_LOSS_T, COM_OBL_RC_ACT) trigger in *vehicle* time; OFFBOARD needs a live
stream; offboard position setpoints are tracked; MANUAL_CONTROL flies POSCTL.
"""

import math
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from protocol_link import Link, m  # noqa: E402

AUTO, LOITER, RTL, LAND, OFFBOARD, POSCTL = 4, 3, 5, 6, 6, 3
REAL32, INT32 = m.MAV_PARAM_TYPE_REAL32, m.MAV_PARAM_TYPE_INT32
POS_MASK = 2552  # position + yaw: velocity, acceleration and yaw rate ignored (as MAVSDK)


def _mode(main, sub=0):
    return (main << 16) | (sub << 24)


def _set(link, name, value, ptype):
    import struct

    raw = struct.unpack("<f", struct.pack("<i", value))[0] if ptype == INT32 else value
    link.param_set(name, raw, ptype)
    link.expect("PARAM_VALUE", cond=lambda p: p.param_id == name)


def _takeoff(link, alt=4.0):
    _set(link, "MIS_TAKEOFF_ALT", alt, REAL32)
    link.wait_armable()
    assert link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
    assert link.command(m.MAV_CMD_NAV_TAKEOFF).result == 0
    link.expect("HEARTBEAT", 30.0, lambda h: h.get_srcComponent() == 1 and h.custom_mode == _mode(AUTO, LOITER)
                and h.base_mode & 128, "Hold after the takeoff")


def _wait_mode(link, custom, timeout=10.0):
    return link.expect("HEARTBEAT", timeout, lambda h: h.get_srcComponent() == 1 and h.custom_mode == custom,
                       f"custom_mode {custom}")


def test_gcs_link_loss_returns_in_vehicle_time(vehicle_factory):
    # No GCS link to 14550: a ground station of someone else's on this machine must not feed it heartbeats.
    v = vehicle_factory(speed=4.0, gcs_link=False)
    link = Link(v.link_port("extra0"))
    link.keep("heartbeat", 0.25, link.heartbeat)  # 1 vehicle s apart at speed 4
    _set(link, "COM_DL_LOSS_T", 5.0, REAL32)
    _set(link, "NAV_DLL_ACT", 2, INT32)  # Return
    _set(link, "RTL_RETURN_ALT", 6.0, REAL32)
    _takeoff(link)
    link.pump(0.5)
    # Dated in vehicle time at both ends: the last heartbeat sent, and the failsafe's STATUSTEXT (sent at
    # the transition; the 1 Hz HEARTBEAT would add up to a second of its own). A test process starved by
    # a loaded machine reads vehicle time late, which only lengthens dt: the upper bound has room for it.
    t_lost = link.stop("heartbeat")
    link.expect("STATUSTEXT", 10.0, lambda s: "Connection to ground station lost" in s.text, "link-loss STATUSTEXT")
    dt = (link.last_boot_ms - t_lost) / 1000.0
    print(f"data link loss: failsafe {dt:.3f} vehicle s after the last heartbeat")
    assert 4.9 <= dt <= 6.5, f"failsafe {dt:.2f} vehicle s after the last heartbeat (COM_DL_LOSS_T 5 s)"
    link.text("data link lost")
    _wait_mode(link, _mode(AUTO, RTL), 10.0)
    link.expect("EXTENDED_SYS_STATE", 30.0, lambda s: s.landed_state == m.MAV_LANDED_STATE_LANDING, "landing")
    link.expect("HEARTBEAT", 60.0, lambda h: h.get_srcComponent() == 1 and not h.base_mode & 128,
                "disarmed after the return")
    link.heartbeat()
    link.text("Data link regained")


def test_offboard_stream_tracking_and_loss(vehicle_factory):
    v = vehicle_factory(speed=2.0)
    link = Link(v.link_port("extra0"))
    link.keep("heartbeat", 0.5, link.heartbeat)
    _takeoff(link)
    here = link.expect("LOCAL_POSITION_NED")
    target = [here.x + 4.0, here.y - 3.0, here.z - 1.0]

    def setpoint():
        link.mav.set_position_target_local_ned_send(0, link.target, 1, m.MAV_FRAME_LOCAL_NED, POS_MASK, *target,
                                                    0, 0, 0, 0, 0, 0, math.radians(30.0), 0)

    # A stream that stopped more than COM_OF_LOSS_T ago does not allow OFFBOARD.
    setpoint()
    link.pump(1.0)  # 2 vehicle s
    assert link.set_mode(OFFBOARD).result == m.MAV_RESULT_TEMPORARILY_REJECTED
    link.keep("setpoint", 0.05, setpoint)
    link.pump(0.3)
    assert link.set_mode(OFFBOARD).result == m.MAV_RESULT_ACCEPTED
    # (settled there: when the stream began in vehicle time depends on the wall clock, so the first
    # sample within 0.3 m may still be on the way in)
    pos = link.expect("LOCAL_POSITION_NED", 30.0, lambda p: math.dist((p.x, p.y, p.z), target) < 0.3
                      and math.hypot(p.vx, p.vy) < 0.5, "LOCAL_POSITION_NED settled at the offboard setpoint")
    att = link.expect("ATTITUDE")
    assert abs(math.degrees(att.yaw) - 30.0) < 3.0
    echo = link.expect("POSITION_TARGET_LOCAL_NED")
    assert math.dist((echo.x, echo.y, echo.z), target) < 1e-3 and abs(echo.yaw - math.radians(30.0)) < 1e-3
    still = link.expect("LOCAL_POSITION_NED", 5.0, lambda p: p.time_boot_ms >= pos.time_boot_ms + 1000)
    assert math.dist((still.x, still.y, still.z), target) < 0.3  # and it stays
    # Stop the stream: Hold (COM_OBL_RC_ACT 0) after COM_OF_LOSS_T = 1 s of vehicle time.
    # Dated in vehicle time at both ends: the last setpoint sent, and the failsafe's STATUSTEXT (sent at
    # the transition; the 1 Hz HEARTBEAT would add up to a second of its own).
    t_lost = link.stop("setpoint")
    link.expect("STATUSTEXT", 5.0, lambda s: "offboard setpoints lost" in s.text, "offboard-loss STATUSTEXT")
    dt = (link.last_boot_ms - t_lost) / 1000.0
    print(f"offboard loss: failsafe {dt:.3f} vehicle s after the last setpoint")
    assert 0.9 <= dt <= 1.6, f"failsafe {dt:.2f} vehicle s after the last setpoint (COM_OF_LOSS_T 1 s)"
    _wait_mode(link, _mode(AUTO, LOITER), 5.0)
    # Again with COM_OBL_RC_ACT = Land: the vehicle lands and disarms itself.
    _set(link, "COM_OBL_RC_ACT", 4, INT32)
    link.keep("setpoint", 0.05, setpoint)
    link.pump(0.3)
    assert link.set_mode(OFFBOARD).result == m.MAV_RESULT_ACCEPTED
    link.pump(0.3)
    link.stop("setpoint")
    _wait_mode(link, _mode(AUTO, LAND), 5.0)
    link.expect("HEARTBEAT", 60.0, lambda h: h.get_srcComponent() == 1 and not h.base_mode & 128,
                "disarmed after the failsafe landing")


def test_manual_control_flies_posctl(vehicle_factory):
    v = vehicle_factory(speed=2.0)
    link = Link(v.link_port("extra0"))
    sticks = {"x": 0, "y": 0, "z": 500, "r": 0}  # MANUAL_CONTROL units: +-1000, throttle 0..1000 (500 = hold)

    def send():
        link.mav.manual_control_send(link.target, sticks["x"], sticks["y"], sticks["z"], sticks["r"], 0)

    link.keep("heartbeat", 0.5, link.heartbeat)
    link.wait_armable()
    assert link.set_mode(POSCTL).result == m.MAV_RESULT_TEMPORARILY_REJECTED  # no sticks yet
    link.keep("sticks", 0.05, send)
    link.pump(0.3)
    assert link.set_mode(POSCTL).result == m.MAV_RESULT_ACCEPTED
    assert link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
    sticks["z"] = 800  # climb
    link.expect("LOCAL_POSITION_NED", 30.0, lambda p: p.z < -3.0, "a climb on throttle up")
    sticks["z"] = 500
    sticks["x"] = 600  # forward = north at yaw 0
    p = link.expect("LOCAL_POSITION_NED", 30.0, lambda p: p.x > 5.0, "forward flight on pitch stick")
    assert abs(p.y) < 2.0
    sticks["x"] = 0  # release: brake and hold
    held = link.expect("LOCAL_POSITION_NED", 30.0, lambda p: math.hypot(p.vx, p.vy) < 0.1 and abs(p.vz) < 0.1,
                       "holding with centred sticks")
    link.pump(1.0)
    later = link.expect("LOCAL_POSITION_NED")
    assert math.dist((held.x, held.y, held.z), (later.x, later.y, later.z)) < 0.5
    # Stick loss in POSCTL: the RC-loss failsafe (NAV_RCL_ACT 2 = Return).
    link.stop("sticks")
    _wait_mode(link, _mode(AUTO, RTL), 5.0)
    link.text("manual control lost")
