"""DISTANCE_SENSOR: the range sensor's forward sector (the one nearest the nose), orientation forward."""

import math

from ..dialect import mavlink as m
from . import builder

MSG = "DISTANCE_SENSOR"


def forward_sector(od) -> int | None:
    """The index of the sector whose centre is nearest the nose, or None without one."""
    best, k = 1e9, None
    for i, d in enumerate(od.distances_cm):
        if d == 65535:
            continue
        a = (od.angle_offset_deg + i * od.increment_deg + 180.0) % 360.0 - 180.0
        if abs(a) < best:
            best, k = abs(a), i
    return k


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    od = v.bus.obstacle_distance
    if not od.valid:
        return None
    k = forward_sector(od)
    if k is None:
        return None
    fov = math.radians(od.increment_deg)
    return (od.time_us // 1000, od.min_distance_cm, od.max_distance_cm,
            od.distances_cm[k], od.sensor_type, 0, m.MAV_SENSOR_ROTATION_NONE,
            255, fov, fov, [0.0, 0.0, 0.0, 0.0], 0)


CLASS = m.MAVLink_distance_sensor_message
build = builder(fields, CLASS)
