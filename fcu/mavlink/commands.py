"""COMMAND_LONG / COMMAND_INT: one handler per MAV_CMD, each returning a CommandResult.

`HANDLERS` act on the firmware (`handler(fw, command, t_us)`: through its commander,
mission, frame and cruise speed), the same in the fcu process and in-process MIL runs;
`REPLY_HANDLERS` answer on the link the command came from (`handler(v, command, t_us, ep,
src)`, v = the VehicleInterface). The VehicleInterface acks every copy of a command (MAVSDK
retransmits after 0.5 s), answering a retransmission (confirmation > 0) of a command it
already executed with the same result instead of executing it twice. A refusal's reason goes
out as STATUSTEXT.
"""

from __future__ import annotations

import math

from fcuemu.iolib.wire import LINK_CONTROL_CMD

from ..commander.result import OK, CommandResult, UNSUPPORTED, denied, rejected
from ..commander.failsafe import TERMINATE
from ..modes import HOLD, MISSION, mode_by_custom
from ..modes.orbit import OrbitRequest
from .dialect import mavlink as m

FORCE_MAGIC = 21196


def _nan(x: float) -> bool:
    return x != x


def cmd_arm_disarm(fw, c, t_us):
    force = int(round(c.param2)) == FORCE_MAGIC if not _nan(c.param2) else False
    if c.param1 >= 0.5:
        return fw.commander.request_arm(t_us, force)
    return fw.commander.request_disarm(t_us, force)


def cmd_takeoff(fw, c, t_us):
    alt = c.param7 if c.get_type() == "COMMAND_LONG" else c.z
    return fw.commander.takeoff(t_us, None if _nan(alt) else float(alt))


def cmd_land(fw, c, t_us):
    return fw.commander.land(t_us)


def cmd_rtl(fw, c, t_us):
    return fw.commander.rtl(t_us)


def cmd_set_mode(fw, c, t_us):
    base = 0 if _nan(c.param1) else int(c.param1)
    if not base & m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return denied("DO_SET_MODE: only PX4 custom modes are supported")
    main = 0 if _nan(c.param2) else int(c.param2)
    sub = 0 if _nan(c.param3) else int(c.param3)
    cls = mode_by_custom((main << 16) | (sub << 24))
    if cls is None:
        return CommandResult(UNSUPPORTED, f"unknown PX4 mode main {main} sub {sub}")
    return fw.commander.request_mode(cls.name, t_us)


def cmd_reposition(fw, c, t_us):
    if c.get_type() != "COMMAND_INT":
        return denied("DO_REPOSITION must come as COMMAND_INT")
    e = fw.bus.estimate
    if not e.global_valid:
        return rejected("Reposition denied: no global position")
    if c.x == 0 and c.y == 0:
        lat, lon, _ = fw.frame.to_global(e, e.pos_ned_m)
    else:
        lat, lon = c.x * 1e-7, c.y * 1e-7
    if _nan(c.z):
        alt = e.ref_alt_amsl_m - e.pos_ned_m[2]
    elif c.frame in (m.MAV_FRAME_GLOBAL_RELATIVE_ALT, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
        alt = fw.bus.home.alt_amsl_m + c.z
    else:
        alt = c.z
    target = fw.frame.to_local(e, lat, lon, alt)
    yaw = None if _nan(c.param4) else float(c.param4)
    speed = c.param1 if (not _nan(c.param1) and c.param1 > 0) else None
    return fw.commander.reposition(t_us, target, yaw, speed)


def cmd_orbit(fw, c, t_us):
    """MAV_CMD_DO_ORBIT as PX4 reads it: param7 is the orbit altitude AMSL whatever the frame; in a
    COMMAND_INT, x = y = INT32_MAX means "no centre" (NaN), and x = y = 0x7ff80000 (a NaN sent as an
    integer) is refused."""
    if c.get_type() == "COMMAND_INT":
        if c.x == c.y == 0x7FF80000:
            return denied("Orbit denied: centre x/y invalid (NaN sent as an integer)")
        lat, lon = (math.nan, math.nan) if c.x == c.y == 2**31 - 1 else (c.x * 1e-7, c.y * 1e-7)
        alt = c.z
    else:
        lat, lon, alt = c.param5, c.param6, c.param7
    return fw.commander.orbit(t_us, OrbitRequest(c.param1, c.param2, c.param3, lat, lon, alt))


def cmd_mission_start(fw, c, t_us):
    if not fw.mission.items:
        return rejected("Mission start denied: no mission uploaded")
    first = 0 if _nan(c.param1) else int(c.param1)
    if 0 < first < len(fw.mission.items):
        fw.mission.set_current(first)
    r = fw.commander.request_mode(MISSION, t_us)
    if not r.ok or fw.commander.armed:
        return r
    # PX4's MISSION_START also arms (MAVSDK's start_mission only selects the mode).
    a = fw.commander.request_arm(t_us)
    return a if a.ok else rejected(f"Mission start denied: {a.reason}")


def cmd_change_speed(fw, c, t_us):
    kind = 1 if _nan(c.param1) else int(c.param1)
    speed = c.param2
    if _nan(speed) or speed == -1:
        return OK
    if kind not in (0, 1):  # 2 / 3: climb / descent speed
        return denied(f"DO_CHANGE_SPEED: speed type {kind} not supported (0 airspeed, 1 ground speed)")
    if speed <= 0:
        return denied("DO_CHANGE_SPEED: speed must be positive")
    fw.cruise.set(float(speed))
    return OK


def cmd_set_mission_current(fw, c, t_us):
    ms = fw.mission
    seq = 0 if _nan(c.param1) else int(c.param1)
    if not ms.items:
        return denied("Set mission current denied: no mission uploaded")
    if not 0 <= seq < len(ms.items):
        return denied(f"Set mission current denied: item {seq} outside the mission of {len(ms.items)} items")
    ms.set_current(seq)
    return OK


def cmd_pause_continue(fw, c, t_us):
    if c.param1 < 0.5:  # pause: hold where we are
        return fw.commander.request_mode(HOLD, t_us)
    if not fw.mission.items:
        return rejected("Continue denied: no mission to continue")
    return fw.commander.request_mode(MISSION, t_us)


def cmd_loiter_unlimited(fw, c, t_us):
    return fw.commander.request_mode(HOLD, t_us)


def cmd_set_home(fw, c, t_us):
    if not fw.bus.estimate.global_valid:
        return rejected("Set home denied: no global position")
    if c.param1 >= 0.5:
        fw.commander.set_home_here(t_us)
        return OK
    lat, lon = (c.param5, c.param6) if c.get_type() == "COMMAND_LONG" else (c.x * 1e-7, c.y * 1e-7)
    alt = c.param7 if c.get_type() == "COMMAND_LONG" else c.z
    fw.commander.set_home(t_us, float(lat), float(lon), float(alt))
    return OK


def cmd_request_message(v, c, t_us, ep, src):
    msg_id = -1 if _nan(c.param1) else int(c.param1)
    return v.telemetry.request_message(msg_id, ep)


def cmd_request_autopilot_capabilities(v, c, t_us, ep, src):
    return v.telemetry.request_message(m.MAVLINK_MSG_ID_AUTOPILOT_VERSION, ep)


def cmd_get_home(v, c, t_us, ep, src):
    return v.telemetry.request_message(m.MAVLINK_MSG_ID_HOME_POSITION, ep)


def cmd_get_message_interval(v, c, t_us, ep, src):
    msg_id = -1 if _nan(c.param1) else int(c.param1)
    return v.telemetry.get_message_interval(ep, msg_id)


def cmd_set_message_interval(v, c, t_us, ep, src):
    msg_id = -1 if _nan(c.param1) else int(c.param1)
    interval = -1.0 if _nan(c.param2) else c.param2
    return v.telemetry.set_message_interval(ep, msg_id, interval)


def cmd_flight_termination(fw, c, t_us):
    if c.param1 >= 0.5:
        fw.commander.trigger_failsafe("flight termination commanded", TERMINATE, t_us)
    return OK


def cmd_link_control(v, c, t_us, ep, src):
    return v.links.link_control(c)


def cmd_preflight_calibration(v, c, t_us, ep, src):
    return v.services.calibration.command(c, t_us)


# MAV_CMD -> handler(fw, command, t_us); the second table answers on the link: handler(v, command, t_us, ep, src).
HANDLERS = {
    m.MAV_CMD_COMPONENT_ARM_DISARM: cmd_arm_disarm,
    m.MAV_CMD_NAV_TAKEOFF: cmd_takeoff,
    m.MAV_CMD_NAV_LAND: cmd_land,
    m.MAV_CMD_NAV_RETURN_TO_LAUNCH: cmd_rtl,
    m.MAV_CMD_DO_SET_MODE: cmd_set_mode,
    m.MAV_CMD_DO_REPOSITION: cmd_reposition,
    m.MAV_CMD_DO_ORBIT: cmd_orbit,
    m.MAV_CMD_MISSION_START: cmd_mission_start,
    m.MAV_CMD_DO_CHANGE_SPEED: cmd_change_speed,
    m.MAV_CMD_DO_SET_HOME: cmd_set_home,
    m.MAV_CMD_DO_FLIGHTTERMINATION: cmd_flight_termination,
    m.MAV_CMD_DO_SET_MISSION_CURRENT: cmd_set_mission_current,
    m.MAV_CMD_DO_PAUSE_CONTINUE: cmd_pause_continue,
    m.MAV_CMD_NAV_LOITER_UNLIM: cmd_loiter_unlimited,
}
REPLY_HANDLERS = {
    m.MAV_CMD_REQUEST_MESSAGE: cmd_request_message,
    m.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: cmd_request_autopilot_capabilities,
    m.MAV_CMD_GET_HOME_POSITION: cmd_get_home,
    m.MAV_CMD_SET_MESSAGE_INTERVAL: cmd_set_message_interval,
    m.MAV_CMD_GET_MESSAGE_INTERVAL: cmd_get_message_interval,
    LINK_CONTROL_CMD: cmd_link_control,
    m.MAV_CMD_PREFLIGHT_CALIBRATION: cmd_preflight_calibration,
}
