"""The sensor link (HIL) is alive: samples arrive."""

STALE_US = 200_000


def check(fw, t_us):
    if fw.sensor is None:
        return "no sensor data yet"
    if t_us - fw.sensor.time_us > STALE_US:
        return "sensor data stale"
    return None
