"""EXTENDED_SYS_STATE: landed state (MAVSDK's in_air / landed_state)."""

from ..dialect import mavlink as m
from . import builder

MSG = "EXTENDED_SYS_STATE"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    return (m.MAV_VTOL_STATE_UNDEFINED, v.bus.vehicle_status.landed_state)


CLASS = m.MAVLink_extended_sys_state_message
build = builder(fields, CLASS)
