"""Battery above the low threshold."""


def check(c, t_us):
    b = c.bus.battery
    if not b.valid or c.sensor_faults.battery_lost:
        return "battery: no data"
    if b.remaining < c.params["BAT_LOW_THR"]:
        return f"battery low: {100 * b.remaining:.0f}% remaining"
    return None
