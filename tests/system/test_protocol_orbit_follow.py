"""Orbit and follow target on the wire, at the pymavlink level (a real vehicle, lockstep at speed 4).

DO_ORBIT as COMMAND_INT with PX4's "no centre" (INT32_MAX) and NaN parameters, the POSCTL.ORBIT
custom mode, ORBIT_EXECUTION_STATUS (fields, its NORMAL-link rate in vehicle time, silence once
the orbit is left), refusals with PX4's text; FOLLOW_TARGET reports flying AUTO.FOLLOW_TARGET, the
FLW_TGT_* parameters MAVSDK reads, hostile reports dropped, and the hold when the reports stop.
"""

import math
import pathlib
import struct
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from protocol_link import Link, m  # noqa: E402

REAL32, INT32 = m.MAV_PARAM_TYPE_REAL32, m.MAV_PARAM_TYPE_INT32
INT32_MAX = 2**31 - 1


def _mode(main, sub=0):
    return (main << 16) | (sub << 24)


def _airborne(link, alt=8.0):
    link.param_set("MIS_TAKEOFF_ALT", alt, REAL32)
    link.expect("PARAM_VALUE", cond=lambda p: p.param_id == "MIS_TAKEOFF_ALT")
    link.wait_armable()
    assert link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == m.MAV_RESULT_ACCEPTED
    assert link.command(m.MAV_CMD_NAV_TAKEOFF).result == m.MAV_RESULT_ACCEPTED
    link.expect("HEARTBEAT", 40.0, lambda h: h.get_srcComponent() == 1 and h.custom_mode == _mode(4, 3),
                "Hold after the takeoff")
    return link.expect("GLOBAL_POSITION_INT")


def test_orbit_command_mode_status_and_refusals(vehicle_factory):
    v = vehicle_factory(speed=4.0)
    link = Link(v.link_port("extra0"))
    link.keep("heartbeat", 0.25, link.heartbeat)
    here = _airborne(link)
    # No centre (INT32_MAX), NaN speed / yaw / altitude: PX4's defaults around where it is; -8 m: counter-clockwise.
    ack = link.command_int(m.MAV_CMD_DO_ORBIT, m.MAV_FRAME_GLOBAL, -8.0, math.nan, math.nan, math.nan,
                           INT32_MAX, INT32_MAX, math.nan)
    assert ack.result == m.MAV_RESULT_ACCEPTED
    hb = link.expect("HEARTBEAT", 5.0, lambda h: h.get_srcComponent() == 1 and h.custom_mode == _mode(3, 1),
                     "POSCTL.ORBIT")
    assert not hb.base_mode & m.MAV_MODE_FLAG_AUTO_ENABLED
    first = link.expect("ORBIT_EXECUTION_STATUS", 5.0)
    assert first.radius == -8.0 and first.frame == m.MAV_FRAME_GLOBAL
    assert abs(first.x - here.lat) < 30 and abs(first.y - here.lon) < 30  # the centre: where it was (< 0.5 m)
    assert abs(first.z - here.alt / 1000.0) < 0.5  # AMSL, the altitude it was at
    stamps = [first.time_usec]
    while len(stamps) < 5:
        stamps.append(link.expect("ORBIT_EXECUTION_STATUS", 3.0).time_usec)
    gaps = [(b - a) / 1e6 for a, b in zip(stamps, stamps[1:])]
    assert all(0.45 <= g <= 0.55 for g in gaps), gaps  # 2 Hz of vehicle time: PX4's NORMAL-mode rate
    # PX4's refusals, with its texts; the running orbit goes on.
    assert link.command(m.MAV_CMD_DO_ORBIT, 5000.0).result == m.MAV_RESULT_DENIED
    link.text("Orbit radius limit exceeded")
    nan_x = 0x7FF80000
    assert link.command_int(m.MAV_CMD_DO_ORBIT, m.MAV_FRAME_GLOBAL, 10.0, x=nan_x, y=nan_x).result == \
        m.MAV_RESULT_DENIED
    # A new orbit while orbiting: 6 m clockwise at 2 m/s, centre kept.
    assert link.command(m.MAV_CMD_DO_ORBIT, 6.0, 2.0).result == m.MAV_RESULT_ACCEPTED
    link.expect("ORBIT_EXECUTION_STATUS", 3.0, lambda o: o.radius == 6.0 and abs(o.x - first.x) < 2)
    # Leaving: any mode command; the status stops.
    assert link.set_mode(4, 3).result == m.MAV_RESULT_ACCEPTED
    link.expect("HEARTBEAT", 5.0, lambda h: h.get_srcComponent() == 1 and h.custom_mode == _mode(4, 3), "Hold")
    link.pump(0.3)
    assert link.recv("ORBIT_EXECUTION_STATUS", 1.5) is None


def _report(link, lat_e7, lon_e7, alt):
    nan3 = [math.nan] * 3
    link.mav.follow_target_send(0, 1, lat_e7, lon_e7, alt, nan3, nan3, [1.0, math.nan, math.nan, math.nan], nan3,
                                nan3, 0)


def test_follow_target_reports_parameters_and_the_hold_when_they_stop(vehicle_factory):
    v = vehicle_factory(speed=4.0)
    link = Link(v.link_port("extra0"))
    link.keep("heartbeat", 0.25, link.heartbeat)
    # The parameters MAVSDK's follow_me reads, with PX4's types and defaults.
    for name, ptype, value in (("FLW_TGT_HT", REAL32, 8.0), ("FLW_TGT_DST", REAL32, 8.0), ("FLW_TGT_FA", REAL32, 180.0),
                               ("FLW_TGT_RS", REAL32, 0.1), ("FLW_TGT_MAX_VEL", REAL32, 5.0),
                               ("FLW_TGT_ALT_M", INT32, 0)):
        p = link.param_read(name)
        got = struct.unpack("<i", struct.pack("<f", p.param_value))[0] if ptype == INT32 else p.param_value
        assert p.param_type == ptype and abs(got - value) < 1e-6, (name, p)
    link.param_set("FLW_TGT_HT", 7.0, REAL32)  # under PX4's minimum of 8 m: refused, unchanged
    assert link.expect("PARAM_VALUE", cond=lambda p: p.param_id == "FLW_TGT_HT").param_value == 8.0
    here = _airborne(link, alt=8.0)
    target = (here.lat + int(12.0 / 111_320.0 * 1e7), here.lon)  # 12 m north, on the ground at home
    home_alt = link.expect("HOME_POSITION").altitude / 1000.0
    link.keep("target", 0.2, lambda: _report(link, target[0], target[1], home_alt))
    link.pump(0.5)
    assert link.set_mode(4, 8).result == m.MAV_RESULT_ACCEPTED
    hb = link.expect("HEARTBEAT", 5.0, lambda h: h.get_srcComponent() == 1 and h.custom_mode == _mode(4, 8),
                     "AUTO.FOLLOW_TARGET")
    assert hb.base_mode & m.MAV_MODE_FLAG_AUTO_ENABLED

    def behind(p):  # 8 m south of the target (FLW_TGT_FA 180 from a course of north), 8 m above home: within 0.6 m
        return abs(p.lat - (target[0] - int(8.0 / 111_320.0 * 1e7))) < 54 and abs(p.lon - target[1]) < 80 \
            and abs(p.relative_alt - 8000) < 500

    link.expect("GLOBAL_POSITION_INT", 20.0, behind, "the follow point 8 m behind the target")
    # Hostile reports change nothing: a latitude out of range, a NaN altitude.
    _report(link, 95 * 10**7, target[1], home_alt)
    _report(link, target[0] + 10**6, target[1], math.nan)
    link.pump(1.0)
    p = link.expect("GLOBAL_POSITION_INT")
    assert behind(p), (p.lat - target[0], p.lon - target[1], p.relative_alt)
    # The reports stop: 3 vehicle seconds later the vehicle holds where it follows, still in the mode.
    link.stop("target")
    link.text("no target position for 3 s, holding", timeout=5.0)
    link.pump(1.0)
    p = link.expect("LOCAL_POSITION_NED")
    assert math.hypot(p.vx, p.vy) < 0.3
    p = link.expect("GLOBAL_POSITION_INT")
    assert behind(p), (p.lat - target[0], p.lon - target[1], p.relative_alt)
    assert link.expect("HEARTBEAT", 3.0, lambda h: h.get_srcComponent() == 1).custom_mode == _mode(4, 8)
    # A report again: following resumes.
    link.keep("target", 0.2, lambda: _report(link, target[0], target[1], home_alt))
    link.text("Follow target: following", timeout=5.0)
