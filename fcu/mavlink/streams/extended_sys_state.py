"""EXTENDED_SYS_STATE: landed state (MAVSDK's in_air / landed_state)."""

from ..dialect import mavlink as m

MSG = "EXTENDED_SYS_STATE"


def build(v):
    return m.MAVLink_extended_sys_state_message(m.MAV_VTOL_STATE_UNDEFINED, v.bus.vehicle_status.landed_state)
