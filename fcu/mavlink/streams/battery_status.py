"""BATTERY_STATUS: voltage, current, consumed charge, remaining, charge state."""

from ..dialect import mavlink as m
from . import builder

MSG = "BATTERY_STATUS"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    b = v.bus.battery
    if not b.valid:
        return None
    p = v.params
    cells = [65535] * 10
    cells[0] = min(65534, int(round(b.voltage_v * 1000)))
    if b.remaining < p["BAT_EMERGEN_THR"]:
        state = m.MAV_BATTERY_CHARGE_STATE_EMERGENCY
    elif b.remaining < p["BAT_CRIT_THR"]:
        state = m.MAV_BATTERY_CHARGE_STATE_CRITICAL
    elif b.remaining < p["BAT_LOW_THR"]:
        state = m.MAV_BATTERY_CHARGE_STATE_LOW
    else:
        state = m.MAV_BATTERY_CHARGE_STATE_OK
    return (0, m.MAV_BATTERY_FUNCTION_ALL, m.MAV_BATTERY_TYPE_LIPO, 32767, cells,
            int(round(b.current_a * 100)), int(round(b.consumed_mah)), -1,
            int(round(b.remaining * 100)), 0, state)


CLASS = m.MAVLink_battery_status_message
build = builder(fields, CLASS)
