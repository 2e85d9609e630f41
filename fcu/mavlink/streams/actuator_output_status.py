"""ACTUATOR_OUTPUT_STATUS: motor commands 0..1 in PX4 motor order (MAVSDK's actuator_output_status)."""

from ..dialect import mavlink as m

MSG = "ACTUATOR_OUTPUT_STATUS"


def build(v):
    o = v.bus.actuator_outputs
    u = list(o.controls[:4]) + [0.0] * 28
    return m.MAVLink_actuator_output_status_message(v.time_us, 0xF if o.armed else 0, u)
