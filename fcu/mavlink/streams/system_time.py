"""SYSTEM_TIME: vehicle time (boot ms) and the vehicle's unix time (--utc-start + vehicle time)."""

from ..dialect import mavlink as m

MSG = "SYSTEM_TIME"


def build(v):
    return m.MAVLink_system_time_message(v.utc_us(), v.time_boot_ms())
