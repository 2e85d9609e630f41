"""HEARTBEAT: PX4 identity, base_mode flags and PX4 custom_mode."""

from ..dialect import mavlink as m
from . import builder

MSG = "HEARTBEAT"


def base_mode(vs) -> int:
    """base_mode flags of a VehicleStatus, as PX4 sets them."""
    b = m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if vs.armed:
        b |= m.MAV_MODE_FLAG_SAFETY_ARMED
    if vs.manual_input:
        b |= m.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED | m.MAV_MODE_FLAG_STABILIZE_ENABLED
    else:
        b |= m.MAV_MODE_FLAG_STABILIZE_ENABLED | m.MAV_MODE_FLAG_GUIDED_ENABLED
        if vs.auto:
            b |= m.MAV_MODE_FLAG_AUTO_ENABLED
    return b


def system_status(bus) -> int:
    vs = bus.vehicle_status
    if vs.terminated:
        return m.MAV_STATE_FLIGHT_TERMINATION
    if bus.sensor is None or bus.estimator_status is None:
        return m.MAV_STATE_BOOT
    if vs.armed and vs.failure_flags:  # the failure detector: the vehicle is tipping over
        return m.MAV_STATE_EMERGENCY
    if vs.failsafe:
        return m.MAV_STATE_CRITICAL
    return m.MAV_STATE_ACTIVE if vs.armed else m.MAV_STATE_STANDBY


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    vs = v.bus.vehicle_status
    return (m.MAV_TYPE_QUADROTOR, m.MAV_AUTOPILOT_PX4, base_mode(vs), vs.custom_mode,
            system_status(v.bus), 3)


CLASS = m.MAVLink_heartbeat_message
build = builder(fields, CLASS)
