"""The mission protocol state machine (fcu/mavlink/mission.py) driven by synthetic messages and a fake clock."""

import math

import pytest

from fcuemu.fcu.mavlink.dialect import mavlink as m
from fcuemu.fcu.mavlink.mission import RETRY_S, TIMEOUT_S, MissionServer
from fcuemu.fcu.mission import store as st

_RX = m.MAVLink(None, srcSystem=1, srcComponent=1)
_CLIENTS = {}


def from_(msg, sysid=245, compid=190):
    codec = _CLIENTS.setdefault((sysid, compid), m.MAVLink(None, srcSystem=sysid, srcComponent=compid))
    return _RX.decode(bytearray(msg.pack(codec)))


class Ep:
    def __init__(self):
        self.sent = []

    def send(self, msg):
        self.sent.append(msg)

    def take(self):
        out, self.sent = self.sent, []
        return out


def item(seq, cmd=16, frame=6, lat=47.3977, lon=8.5456, alt=10.0, p1=0.0, p2=1.0, mt=0):
    return m.MAVLink_mission_item_int_message(1, 1, seq, frame, cmd, 0, 1, p1, p2, 0.0, math.nan,
                                              int(lat * 1e7), int(lon * 1e7), alt, mt)


def make():
    store = st.MissionStore()
    texts = []
    srv = MissionServer(store, lambda sev, t: texts.append(t),
                        lambda: m.MAVLink_mission_current_message(store.current, len(store.items), store.state))
    return store, srv, texts, Ep()


def one(ep, t):
    out = ep.take()
    assert len(out) == 1 and out[0].get_type() == t, [o.get_type() for o in out]
    return out[0]


def upload(srv, ep, items, now=0.0):
    srv.handle(ep, from_(m.MAVLink_mission_count_message(1, 1, len(items))), now)
    while True:
        out = ep.take()
        assert len(out) == 1
        if out[0].get_type() == "MISSION_ACK":
            return out[0]
        srv.handle(ep, from_(items[out[0].seq]), now)


def test_clean_upload_and_ack_to_sender():
    store, srv, _, ep = make()
    items = [item(i, lat=47.0 + i * 1e-4) for i in range(4)]
    ack = upload(srv, ep, items)
    assert (ack.type, ack.target_system, ack.target_component, ack.mission_type) == (0, 245, 190, 0)
    assert [it.x for it in store.items] == [it.x for it in items]
    assert store.state == st.STATE_NOT_STARTED and not srv.active


def test_lost_request_is_retransmitted_in_wall_time_then_given_up():
    store, srv, texts, ep = make()
    srv.handle(ep, from_(m.MAVLink_mission_count_message(1, 1, 3)), 100.0)
    assert one(ep, "MISSION_REQUEST_INT").seq == 0
    srv.tick(100.0 + RETRY_S / 2)
    assert ep.take() == []
    srv.tick(100.0 + RETRY_S)
    assert one(ep, "MISSION_REQUEST_INT").seq == 0
    srv.handle(ep, from_(item(0)), 100.3)
    assert one(ep, "MISSION_REQUEST_INT").seq == 1
    t = 100.3
    while srv.active:
        t += RETRY_S
        srv.tick(t)
    out = ep.take()
    assert all(o.seq == 1 for o in out[:-1]) and out[-1].type == m.MAV_MISSION_OPERATION_CANCELLED
    assert TIMEOUT_S <= t - 100.3 <= TIMEOUT_S + RETRY_S
    assert store.items == () and "timed out" in texts[-1]


def test_duplicates_unrequested_and_restart():
    store, srv, _, ep = make()
    items = [item(i, alt=10.0 + i) for i in range(5)]
    srv.handle(ep, from_(m.MAVLink_mission_count_message(1, 1, 5)), 0.0)
    assert one(ep, "MISSION_REQUEST_INT").seq == 0
    srv.handle(ep, from_(items[0]), 0.0)
    assert one(ep, "MISSION_REQUEST_INT").seq == 1
    srv.handle(ep, from_(items[0]), 0.0)  # duplicate: ignored
    srv.handle(ep, from_(items[3]), 0.0)  # unrequested: kept quietly
    assert ep.take() == [] and srv.stats["duplicates"] == 1
    srv.handle(ep, from_(items[1]), 0.0)
    assert one(ep, "MISSION_REQUEST_INT").seq == 2
    srv.handle(ep, from_(items[2]), 0.0)
    assert one(ep, "MISSION_REQUEST_INT").seq == 4  # 3 arrived already
    # A new COUNT restarts from scratch (the partial upload is dropped).
    short = [item(i, alt=50.0) for i in range(2)]
    assert upload(srv, ep, short).type == 0
    assert [it.z for it in store.items] == [50.0, 50.0]
    # Repeating the last item after the final ACK gets the ACK again.
    srv.handle(ep, from_(short[1]), 1.0)
    assert one(ep, "MISSION_ACK").type == 0


@pytest.mark.parametrize("bad, code", [
    (item(1, cmd=31999), m.MAV_MISSION_UNSUPPORTED),
    (item(1, frame=1), m.MAV_MISSION_UNSUPPORTED_FRAME),
    (item(1, lat=-95.0), m.MAV_MISSION_INVALID_PARAM5_X),
    (item(1, p2=-1.0), m.MAV_MISSION_INVALID_PARAM2),
    (item(1, alt=math.inf), m.MAV_MISSION_INVALID_PARAM7),
    (item(1, cmd=93, frame=2, p1=-1.0), m.MAV_MISSION_INVALID_PARAM1),
    (item(7), m.MAV_MISSION_INVALID_SEQUENCE),
])
def test_bad_item_keeps_the_old_mission(bad, code):
    store, srv, texts, ep = make()
    good = [item(i, alt=5.0) for i in range(3)]
    assert upload(srv, ep, good).type == 0
    srv.handle(ep, from_(m.MAVLink_mission_count_message(1, 1, 3)), 0.0)
    one(ep, "MISSION_REQUEST_INT")
    srv.handle(ep, from_(item(0, alt=99.0)), 0.0)
    one(ep, "MISSION_REQUEST_INT")
    srv.handle(ep, from_(bad), 0.0)
    ack = one(ep, "MISSION_ACK")
    assert ack.type == code
    assert [it.z for it in store.items] == [5.0] * 3 and not srv.active and "rejected" in texts[-1]


def test_other_client_denied_while_busy():
    store, srv, _, ep = make()
    srv.handle(ep, from_(m.MAVLink_mission_count_message(1, 1, 2)), 0.0)
    one(ep, "MISSION_REQUEST_INT")
    srv.handle(ep, from_(m.MAVLink_mission_count_message(1, 1, 2), sysid=7), 0.1)
    ack = one(ep, "MISSION_ACK")
    assert ack.type == m.MAV_MISSION_DENIED and ack.target_system == 7
    srv.handle(ep, from_(item(0), sysid=7), 0.1)  # not the uploader's item: ignored
    assert ep.take() == []


def test_download_random_access_float_items_and_types():
    store, srv, _, ep = make()
    store.replace([st.MissionItem(i, 6, 16, 0, 1, 0, math.nan, 473977000 + i, 85456000, 10.0) for i in range(3)])
    srv.handle(ep, from_(m.MAVLink_mission_request_list_message(1, 1, 0)), 0.0)
    assert one(ep, "MISSION_COUNT").count == 3
    store.clear()  # the download keeps serving its snapshot
    for seq in (2, 0, 1, 1):
        srv.handle(ep, from_(m.MAVLink_mission_request_int_message(1, 1, seq, 0)), 0.0)
        assert one(ep, "MISSION_ITEM_INT").x == 473977000 + seq
    srv.handle(ep, from_(m.MAVLink_mission_request_message(1, 1, 2, 0)), 0.0)
    it = one(ep, "MISSION_ITEM")
    assert it.x == pytest.approx(47.3977002, abs=1e-6)
    srv.handle(ep, from_(m.MAVLink_mission_request_int_message(1, 1, 3, 0)), 0.0)
    assert one(ep, "MISSION_ACK").type == m.MAV_MISSION_INVALID_SEQUENCE
    srv.handle(ep, from_(m.MAVLink_mission_ack_message(1, 1, 0, 0)), 0.0)
    assert srv.stats["downloads"] == 1
    for mt in (1, 2):  # a vehicle without fence / rally stores refuses those lists honestly
        srv.handle(ep, from_(m.MAVLink_mission_request_list_message(1, 1, mt)), 0.0)
        assert one(ep, "MISSION_ACK").type == m.MAV_MISSION_UNSUPPORTED
        srv.handle(ep, from_(m.MAVLink_mission_count_message(1, 1, 2, mt)), 0.0)
        assert one(ep, "MISSION_ACK").type == m.MAV_MISSION_UNSUPPORTED
        srv.handle(ep, from_(m.MAVLink_mission_clear_all_message(1, 1, mt)), 0.0)
        assert one(ep, "MISSION_ACK").type == m.MAV_MISSION_UNSUPPORTED
    srv.handle(ep, from_(m.MAVLink_mission_request_list_message(1, 1, 7)), 0.0)
    assert one(ep, "MISSION_ACK").type == m.MAV_MISSION_UNSUPPORTED


def test_set_current_and_clear():
    store, srv, texts, ep = make()
    assert upload(srv, ep, [item(i) for i in range(3)]).type == 0
    srv.handle(ep, from_(m.MAVLink_mission_set_current_message(1, 1, 2)), 0.0)
    assert one(ep, "MISSION_CURRENT").seq == 2 and store.current == 2
    srv.handle(ep, from_(m.MAVLink_mission_set_current_message(1, 1, 5)), 0.0)
    assert one(ep, "MISSION_CURRENT").seq == 2 and "refused" in texts[-1]
    srv.handle(ep, from_(m.MAVLink_mission_clear_all_message(1, 1, 0)), 0.0)
    assert one(ep, "MISSION_ACK").type == 0 and store.items == () and store.state == st.STATE_NO_MISSION
    srv.handle(ep, from_(m.MAVLink_mission_count_message(1, 1, 0)), 0.0)
    assert one(ep, "MISSION_ACK").type == 0
