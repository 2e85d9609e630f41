"""SYSTEM_TIME: vehicle time (boot ms) and the vehicle's unix time (--utc-start + vehicle time)."""

from ..dialect import mavlink as m
from . import builder

MSG = "SYSTEM_TIME"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    return (v.utc_us(), v.time_boot_ms())


CLASS = m.MAVLink_system_time_message
build = builder(fields, CLASS)
