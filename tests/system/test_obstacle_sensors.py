"""The range sensor over MAVLink: the sim's OBSTACLE_DISTANCE reaches a ground station as PX4 streams it,
with DISTANCE_SENSOR for the forward sector (real sim and fcu processes, a pymavlink client)."""

from .protocol_link import Link, m

WORLD = {"obstacles": [{"type": "cylinder", "center_ne_m": [5.0, 0.0], "radius_m": 1.0, "height_m": 6.0}],
         "range_sensor": {"rate_hz": 10.0, "sectors": 72, "max_range_m": 20.0, "min_range_m": 0.2}}


def test_obstacle_distance_and_distance_sensor_reach_the_ground(vehicle_factory):
    v = vehicle_factory(speed=4.0, world=WORLD, noise=False)
    link = Link(v.link_port("extra0"))
    try:
        od = link.recv("OBSTACLE_DISTANCE", 15.0)
        assert od is not None, "no OBSTACLE_DISTANCE"
        assert od.sensor_type == m.MAV_DISTANCE_SENSOR_LASER and od.frame == m.MAV_FRAME_BODY_FRD
        assert od.increment_f == 5.0 and od.increment == 5 and od.angle_offset == 0.0
        assert (od.min_distance, od.max_distance) == (20, 2000)
        assert od.distances[0] == 400           # the nose: the pillar's wall 4 m north
        assert od.distances[36] == 2001         # behind: nothing within 20 m (max_distance + 1)
        assert len(od.distances) == 72 and 65535 not in od.distances
        ds = link.recv("DISTANCE_SENSOR", 15.0)
        assert ds is not None, "no DISTANCE_SENSOR"
        assert ds.current_distance == 400 and ds.orientation == m.MAV_SENSOR_ROTATION_NONE
        assert (ds.min_distance, ds.max_distance, ds.type) == (20, 2000, m.MAV_DISTANCE_SENSOR_LASER)
    finally:
        link.close()


def test_a_forward_depth_sensor_fills_only_its_sectors(vehicle_factory):
    world = {**WORLD, "range_sensor": {"rate_hz": 5.0, "fov_deg": 90.0, "sectors": 9, "max_range_m": 10.0}}
    v = vehicle_factory(speed=4.0, world=world, noise=False)
    link = Link(v.link_port("extra0"))
    try:
        od = link.recv("OBSTACLE_DISTANCE", 15.0)
        assert od is not None
        assert od.increment_f == 10.0 and od.angle_offset == -40.0
        assert od.distances[4] == 400 and od.distances[9:] == [65535] * 63  # sector 4 looks ahead
    finally:
        link.close()
