"""The one place the fcu picks its MAVLink dialect: MAVLink 2, common message set.

pymavlink does all framing, CRC and signing (MAVSDK needs MAVLink 2: extension
fields such as MISSION_CURRENT.mission_state and signing exist only there).
"""

from pymavlink.dialects.v20 import common as mavlink

__all__ = ["mavlink"]
