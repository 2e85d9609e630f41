"""SERVO_OUTPUT_RAW: motor outputs as PWM microseconds (1000 + 1000 u; 900 disarmed), PX4 motor order."""

from ..dialect import mavlink as m
from . import builder

MSG = "SERVO_OUTPUT_RAW"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    o = v.bus.actuator_outputs
    pwm = [int(1000 + 1000 * u) if o.armed else 900 for u in o.controls[:4]] + [0] * 12
    return (v.time_us & 0xFFFFFFFF, 0, *pwm)


CLASS = m.MAVLink_servo_output_raw_message
build = builder(fields, CLASS)
