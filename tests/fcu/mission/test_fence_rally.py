"""Geofence and rally lists: their items, the shapes they make, and the mission protocol for both types."""

import math

import pytest
from pymavlink.dialects.v20 import common as m

from fcuemu.fcu.mavlink.mission import MissionServer
from fcuemu.fcu.mission import fence as fc
from fcuemu.fcu.mission import rally as rl
from fcuemu.fcu.mission import store as st

LAT, LON = 47.3977, 8.5456


def fence_item(seq, cmd, p1, lat=LAT, lon=LON, frame=5):
    return st.MissionItem(seq, frame, cmd, p1, 0.0, 0.0, 0.0, int(lat * 1e7), int(lon * 1e7), 0.0)


def square(first_seq, inclusion=True, d=0.001):
    cmd = fc.FENCE_POLYGON_INCLUSION if inclusion else fc.FENCE_POLYGON_EXCLUSION
    corners = [(LAT - d, LON - d), (LAT - d, LON + d), (LAT + d, LON + d), (LAT + d, LON - d)]
    return [fence_item(first_seq + i, cmd, 4, lat, lon) for i, (lat, lon) in enumerate(corners)]


def test_polygons_circles_and_a_return_point_make_shapes():
    items = square(0) + [fence_item(4, fc.FENCE_CIRCLE_EXCLUSION, 20.0), fence_item(5, fc.FENCE_RETURN_POINT, 0)]
    f = fc.FenceStore()
    f.replace(items)
    poly, circle = f.shapes
    assert isinstance(poly, fc.Polygon) and poly.inclusion and len(poly.vertices) == 4
    assert isinstance(circle, fc.Circle) and not circle.inclusion and circle.radius_m == 20.0
    assert f.return_point == pytest.approx((LAT, LON)) and f.items == tuple(items) and f.version == 1


@pytest.mark.parametrize("items, code, text", [
    (square(0)[:3], st.MISSION_INVALID_PARAM1, "needs 4 consecutive"),
    ([fence_item(0, fc.FENCE_POLYGON_INCLUSION, 2), fence_item(1, fc.FENCE_POLYGON_INCLUSION, 2)],
     st.MISSION_INVALID_PARAM1, "vertex count"),
    ([fence_item(0, fc.FENCE_CIRCLE_INCLUSION, 0.0)], st.MISSION_INVALID_PARAM1, "radius"),
    ([fence_item(0, fc.FENCE_CIRCLE_INCLUSION, math.nan)], st.MISSION_INVALID_PARAM1, "radius"),
    ([fence_item(0, fc.FENCE_CIRCLE_INCLUSION, 5.0, frame=1)], st.MISSION_UNSUPPORTED_FRAME, "frame"),
    ([fence_item(0, 16, 5.0)], st.MISSION_UNSUPPORTED, "not a fence item"),
    ([fence_item(0, fc.FENCE_CIRCLE_INCLUSION, 5.0, lat=95.0)], st.MISSION_INVALID_PARAM5_X, "latitude"),
    ([fence_item(1, fc.FENCE_CIRCLE_INCLUSION, 5.0)], st.MISSION_INVALID_SEQUENCE, "seq"),
])
def test_a_bad_fence_is_refused_whole_and_the_old_one_stays(items, code, text):
    f = fc.FenceStore()
    f.replace([fence_item(0, fc.FENCE_CIRCLE_INCLUSION, 50.0)])
    with pytest.raises(st.MissionError, match=text) as e:
        f.replace(items)
    assert e.value.code == code and len(f.shapes) == 1 and f.version == 1


def test_rally_points_keep_their_altitude_frame():
    r = rl.RallyStore()
    r.replace([st.MissionItem(0, 6, rl.RALLY_POINT, 0, 0, 0, 0, int(LAT * 1e7), int(LON * 1e7), 12.0),
               st.MissionItem(1, 5, rl.RALLY_POINT, 0, 0, 0, 0, int(LAT * 1e7), int(LON * 1e7), 500.0)])
    assert [(p.alt_m, p.relative) for p in r.points] == [(12.0, True), (500.0, False)]
    with pytest.raises(st.MissionError, match="not a rally point"):
        r.replace([st.MissionItem(0, 6, 16, 0, 0, 0, 0, 0, 0, 12.0)])
    with pytest.raises(st.MissionError, match="at most"):
        r.replace([st.MissionItem(i, 6, rl.RALLY_POINT, 0, 0, 0, 0, 0, 0, 1.0) for i in range(rl.MAX_ITEMS + 1)])
    assert len(r.points) == 2


# -- the protocol ---------------------------------------------------------------------------------------
class Ep:
    def __init__(self):
        self.out = []

    def send(self, msg):
        self.out.append(msg)

    def take(self):
        out, self.out = self.out, []
        return out


def _from(msg, src=(255, 190)):
    msg.get_srcSystem = lambda: src[0]
    msg.get_srcComponent = lambda: src[1]
    return msg


def _server():
    mission, fence, rally = st.MissionStore(), fc.FenceStore(), rl.RallyStore()
    texts = []
    srv = MissionServer(mission, lambda sev, t: texts.append(t), None, fence, rally)
    return srv, mission, fence, rally, texts


def _upload(srv, ep, items, mt):
    srv.handle(ep, _from(m.MAVLink_mission_count_message(1, 1, len(items), mt)), 0.0)
    for _ in range(len(items) + 1):
        out = ep.take()
        assert len(out) == 1, [o.get_type() for o in out]
        if out[0].get_type() == "MISSION_ACK":
            return out[0]
        req = out[0]
        assert req.get_type() == "MISSION_REQUEST_INT" and req.mission_type == mt
        it = items[req.seq]
        srv.handle(ep, _from(m.MAVLink_mission_item_int_message(1, 1, it.seq, it.frame, it.command, 0, 1, it.param1,
                                                                it.param2, it.param3, it.param4, it.x, it.y, it.z,
                                                                mt)), 0.0)
    raise AssertionError("no MISSION_ACK")


def test_fence_and_rally_upload_download_and_clear_beside_the_mission():
    srv, mission, fence, rally, texts = _server()
    ep = Ep()
    items = square(0) + [fence_item(4, fc.FENCE_CIRCLE_INCLUSION, 80.0)]
    ack = _upload(srv, ep, items, m.MAV_MISSION_TYPE_FENCE)
    assert ack.type == m.MAV_MISSION_ACCEPTED and ack.mission_type == m.MAV_MISSION_TYPE_FENCE
    assert len(fence.shapes) == 2 and mission.items == ()
    points = [st.MissionItem(0, 6, rl.RALLY_POINT, 0, 0, 0, 0, int(LAT * 1e7), int(LON * 1e7), 10.0)]
    assert _upload(srv, ep, points, m.MAV_MISSION_TYPE_RALLY).type == m.MAV_MISSION_ACCEPTED
    assert len(rally.points) == 1
    # Download the fence back, item by item, with its own type.
    srv.handle(ep, _from(m.MAVLink_mission_request_list_message(1, 1, m.MAV_MISSION_TYPE_FENCE)), 0.0)
    (count,) = ep.take()
    assert count.count == 5 and count.mission_type == m.MAV_MISSION_TYPE_FENCE
    for seq in range(5):
        srv.handle(ep, _from(m.MAVLink_mission_request_int_message(1, 1, seq, m.MAV_MISSION_TYPE_FENCE)), 0.0)
        (got,) = ep.take()
        assert (got.command, got.x, got.param1, got.current) == (items[seq].command, items[seq].x,
                                                                 items[seq].param1, 0)
    # A broken polygon: refused, the fence as it was, a reason said.
    ack = _upload(srv, ep, square(0)[:2], m.MAV_MISSION_TYPE_FENCE)
    assert ack.type == m.MAV_MISSION_INVALID_PARAM1 and len(fence.shapes) == 2
    assert "Geofence upload rejected" in texts[-1]
    # Clearing all clears the three lists.
    srv.handle(ep, _from(m.MAVLink_mission_clear_all_message(1, 1, m.MAV_MISSION_TYPE_ALL)), 0.0)
    assert ep.take()[0].type == m.MAV_MISSION_ACCEPTED
    assert fence.shapes == () and rally.points == () and mission.items == ()


def test_one_upload_at_a_time_across_types():
    srv, *_ = _server()
    ep = Ep()
    srv.handle(ep, _from(m.MAVLink_mission_count_message(1, 1, 3, m.MAV_MISSION_TYPE_FENCE)), 0.0)
    assert ep.take()[0].get_type() == "MISSION_REQUEST_INT"
    srv.handle(ep, _from(m.MAVLink_mission_count_message(1, 1, 2, m.MAV_MISSION_TYPE_MISSION)), 0.1)
    assert ep.take()[0].type == m.MAV_MISSION_DENIED
