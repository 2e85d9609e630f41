"""MISSION_CURRENT: current item, total, mission state (MAVSDK's mission progress / finished)."""

from ..dialect import mavlink as m
from . import builder

MSG = "MISSION_CURRENT"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    ms = v.mission
    in_mission = 1 if v.bus.vehicle_status.in_mission else 0
    return (ms.current, len(ms.items), ms.state, in_mission)


CLASS = m.MAVLink_mission_current_message
build = builder(fields, CLASS)
