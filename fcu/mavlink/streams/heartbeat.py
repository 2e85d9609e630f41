"""HEARTBEAT: PX4 identity, base_mode flags and PX4 custom_mode."""

from ..dialect import mavlink as m

MSG = "HEARTBEAT"

_MANUAL = {"MANUAL", "STABILIZED", "ALTCTL", "POSCTL"}


def base_mode(fw) -> int:
    c = fw.commander
    mode = c.mode
    b = m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if c.armed:
        b |= m.MAV_MODE_FLAG_SAFETY_ARMED
    if mode.name in _MANUAL:
        b |= m.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | m.MAV_MODE_FLAG_STABILIZE_ENABLED
    else:
        b |= m.MAV_MODE_FLAG_STABILIZE_ENABLED | m.MAV_MODE_FLAG_GUIDED_ENABLED
        if mode.auto:
            b |= m.MAV_MODE_FLAG_AUTO_ENABLED
    return b


def system_status(fw) -> int:
    c = fw.commander
    if c.terminated:
        return m.MAV_STATE_FLIGHT_TERMINATION
    if fw.sensor is None or fw.estimator_status is None:
        return m.MAV_STATE_BOOT
    if c.failsafe:
        return m.MAV_STATE_CRITICAL
    return m.MAV_STATE_ACTIVE if c.armed else m.MAV_STATE_STANDBY


def build(v):
    fw = v.fw
    return m.MAVLink_heartbeat_message(m.MAV_TYPE_QUADROTOR, m.MAV_AUTOPILOT_PX4, base_mode(fw),
                                       fw.commander.mode.custom_mode, system_status(fw), 3)
