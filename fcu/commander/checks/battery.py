"""Battery above the low threshold."""


def check(fw, t_us):
    b = fw.battery
    if not b.valid:
        return "battery: no data"
    if b.remaining < fw.params["BAT_LOW_THR"]:
        return f"battery low: {100 * b.remaining:.0f}% remaining"
    return None
