"""ACTUATOR_OUTPUT_STATUS: motor commands 0..1 in PX4 motor order (MAVSDK's actuator_output_status)."""

from ..dialect import mavlink as m
from . import builder

MSG = "ACTUATOR_OUTPUT_STATUS"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    o = v.bus.actuator_outputs
    u = list(o.controls[:4]) + [0.0] * 28
    return (v.time_us, 0xF if o.armed else 0, u)


CLASS = m.MAVLink_actuator_output_status_message
build = builder(fields, CLASS)
