"""The sensor link (HIL) is alive: samples arrive."""

STALE_US = 200_000


def check(c, t_us):
    s = c.bus.sensor
    if s is None:
        return "no sensor data yet"
    if t_us - s.time_us > STALE_US:
        return "sensor data stale"
    return None
