"""OBSTACLE_DISTANCE: the range sensor's sectors, as the simulator reported them (PX4 obstacle_distance_fused)."""

from ..dialect import mavlink as m
from . import builder

MSG = "OBSTACLE_DISTANCE"


def fields(v):
    """The message's constructor arguments (pymavlink's order), or None: nothing to say."""
    od = v.bus.obstacle_distance
    if not od.valid:
        return None
    inc = od.increment_deg
    return (od.time_us, od.sensor_type, list(od.distances_cm),
            min(255, int(round(inc))), od.min_distance_cm, od.max_distance_cm,
            inc, od.angle_offset_deg, od.frame)


CLASS = m.MAVLink_obstacle_distance_message
build = builder(fields, CLASS)
