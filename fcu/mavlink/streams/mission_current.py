"""MISSION_CURRENT: current item, total, mission state (MAVSDK's mission progress / finished)."""

from ..dialect import mavlink as m

MSG = "MISSION_CURRENT"


def build(v):
    ms = v.mission
    in_mission = 1 if v.bus.vehicle_status.in_mission else 0
    return m.MAVLink_mission_current_message(ms.current, len(ms.items), ms.state, in_mission)
