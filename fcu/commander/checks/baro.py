"""Barometer present and updating."""

STALE_US = 500_000


def check(fw, t_us):
    if fw.last_baro_us < 0 or t_us - fw.last_baro_us > STALE_US:
        return "barometer: no data"
    return None
