"""Barometer present and updating."""

STALE_US = 500_000


def check(c, t_us):
    t_baro = c.bus.sensor_times.baro_us
    if t_baro < 0 or t_us - t_baro > STALE_US:
        return "barometer: no data"
    return None
