"""Mission protocol edges against a real vehicle, at the pymavlink level (fcu/mavlink/mission.py).

Lost items (the vehicle re-requests), duplicated and unrequested items, a restart by a
new MISSION_COUNT, a timed-out upload, out-of-order download requests, bad items (the
matching MISSION_ACK error, the stored mission unchanged), PX4's whole-mission checks
against home, fence / rally lists beside it, set current, a lost final ACK, and messages
addressed to another system (ignored).
"""

import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from protocol_link import Link, m  # noqa: E402

LAT, LON = 47.397742, 8.545594


def _items(link, n, alt=10.0):
    return [link.item(i, LAT + 1e-4 * i, LON, alt) for i in range(n)]


def _same(downloaded, uploaded):
    return [(d.seq, d.command, d.x, d.y, d.z) for d in downloaded] == [(u.seq, u.command, u.x, u.y, u.z)
                                                                     for u in uploaded]


def test_upload_lost_duplicated_and_unrequested_items(vehicle_factory):
    v = vehicle_factory(speed=1.0)
    link = Link(v.link_port("extra0"))
    items = _items(link, 6)
    link.mav.mission_count_send(link.target, 1, len(items), 0)
    requests = []
    dropped = False
    t_drop = None
    while True:
        msg = link.expect(["MISSION_REQUEST_INT", "MISSION_ACK"], 5.0)
        if msg.get_type() == "MISSION_ACK":
            ack = msg
            break
        requests.append(msg.seq)
        if msg.seq == 2 and not dropped:  # lose the answer to the first request for item 2
            dropped, t_drop = True, time.monotonic()
            continue
        if msg.seq == 2:
            retry_after = time.monotonic() - t_drop
        link.mav.send(items[msg.seq])
        link.mav.send(items[msg.seq])  # every item twice
        if msg.seq == 3:
            link.mav.send(items[5])  # an item nobody asked for yet: kept, never requested
    assert ack.type == m.MAV_MISSION_ACCEPTED and ack.mission_type == 0
    assert ack.target_system == 255 and ack.target_component == 190
    assert requests.count(2) >= 2, f"item 2 was not requested again after it was lost: {requests}"
    assert 0.2 <= retry_after < 1.5, f"re-request after {retry_after:.2f} s (RETRY_S 0.25 s, wall clock)"
    assert 5 not in requests, f"item 5 arrived unrequested and was still requested: {requests}"
    assert link.recv("MISSION_ACK", 0.5) is None, "a second MISSION_ACK for one upload"
    assert _same(link.download(), items)


def test_new_count_restarts_and_timeout_abandons(vehicle_factory):
    v = vehicle_factory(speed=1.0)
    link = Link(v.link_port("extra0"))
    first = _items(link, 4)
    assert link.upload(first).type == m.MAV_MISSION_ACCEPTED
    # Start a 5-item upload, answer two requests, then restart with 2 items.
    link.mav.mission_count_send(link.target, 1, 5, 0)
    for _ in range(2):
        req = link.expect("MISSION_REQUEST_INT")
        link.mav.send(link.item(req.seq, LAT, LON + 1e-4, 20.0))
    assert link.expect("MISSION_REQUEST_INT").seq == 2
    second = [link.item(i, LAT, LON + 2e-4 * (i + 1), 30.0) for i in range(2)]
    assert link.upload(second).type == m.MAV_MISSION_ACCEPTED
    assert _same(link.download(), second)
    # An upload the client abandons: re-requested every RETRY_S, cancelled after TIMEOUT_S; mission unchanged.
    link.mav.mission_count_send(link.target, 1, 3, 0)
    t0 = time.monotonic()
    seen = 0
    while True:
        msg = link.expect(["MISSION_REQUEST_INT", "MISSION_ACK"], 8.0)
        if msg.get_type() == "MISSION_ACK":
            break
        assert msg.seq == 0
        seen += 1
    waited = time.monotonic() - t0
    assert msg.type == m.MAV_MISSION_OPERATION_CANCELLED
    assert seen >= 5, f"only {seen} requests before giving up"
    assert 4.5 < waited < 7.5, f"gave up after {waited:.1f} s (TIMEOUT_S 5 s)"
    link.text("timed out")
    assert _same(link.download(), second)


def test_bad_items_rejected_mission_unchanged(vehicle_factory):
    v = vehicle_factory(speed=1.0)
    link = Link(v.link_port("extra0"))
    good = _items(link, 3)
    assert link.upload(good).type == m.MAV_MISSION_ACCEPTED
    cases = [
        (link.item(1, LAT, LON, 10.0, command=31999), m.MAV_MISSION_UNSUPPORTED, "not supported"),
        (link.item(1, LAT, LON, 10.0, frame=m.MAV_FRAME_LOCAL_NED), m.MAV_MISSION_UNSUPPORTED_FRAME, "frame"),
        (link.item(1, 95.0, LON, 10.0), m.MAV_MISSION_INVALID_PARAM5_X, "latitude"),
        (link.item(1, LAT, LON, 10.0, p1=-3.0), m.MAV_MISSION_INVALID_PARAM1, "hold time"),
        (link.item(1, LAT, LON, float("nan")), m.MAV_MISSION_INVALID_PARAM7, "altitude"),
    ]
    for bad, code, why in cases:
        items = _items(link, 3, alt=50.0)
        items[1] = bad
        ack = link.upload(items)
        assert ack.type == code, f"{why}: MISSION_ACK {ack.type}, expected {code}"
        link.text(why)
        assert _same(link.download(), good), f"{why}: the stored mission changed"
    # A count past the capacity.
    link.mav.mission_count_send(link.target, 1, 5000, 0)
    assert link.expect("MISSION_ACK").type == m.MAV_MISSION_NO_SPACE


def test_download_out_of_order_and_float_items(vehicle_factory):
    v = vehicle_factory(speed=1.0)
    link = Link(v.link_port("extra0"))
    items = _items(link, 5)
    assert link.upload(items).type == m.MAV_MISSION_ACCEPTED
    link.mav.mission_request_list_send(link.target, 1, 0)
    count = link.expect("MISSION_COUNT")
    assert count.count == 5 and count.target_system == 255
    for seq in (4, 0, 2, 2, 1, 3):
        link.mav.mission_request_int_send(link.target, 1, seq, 0)
        it = link.expect("MISSION_ITEM_INT", cond=lambda i, s=seq: i.seq == s)
        assert (it.x, it.y, it.z, it.command) == (items[seq].x, items[seq].y, items[seq].z, items[seq].command)
    link.mav.mission_request_int_send(link.target, 1, 7, 0)
    assert link.expect("MISSION_ACK").type == m.MAV_MISSION_INVALID_SEQUENCE
    # The old float protocol: MISSION_REQUEST is answered with MISSION_ITEM in degrees (as PX4).
    link.mav.mission_request_send(link.target, 1, 3, 0)
    it = link.expect("MISSION_ITEM", cond=lambda i: i.seq == 3)
    assert abs(it.x - (LAT + 3e-4)) < 1e-5 and abs(it.y - LON) < 1e-5  # float32 degrees
    link.mav.mission_ack_send(link.target, 1, m.MAV_MISSION_ACCEPTED, 0)
    # A float upload (MISSION_ITEM) works too.
    link.mav.mission_count_send(link.target, 1, 2, 0)
    for _ in range(2):
        req = link.expect(["MISSION_REQUEST_INT"])
        link.mav.mission_item_send(link.target, 1, req.seq, m.MAV_FRAME_GLOBAL_RELATIVE_ALT, 16, 0, 1, 0, 1, 0,
                                   float("nan"), LAT + 1e-4 * req.seq, LON, 15.0, 0)
    assert link.expect("MISSION_ACK").type == m.MAV_MISSION_ACCEPTED
    back = link.download()
    assert len(back) == 2
    for got, want in zip(back, (LAT, LAT + 1e-4)):
        assert abs(got.x * 1e-7 - want) < 1e-5  # float32 degrees on the wire


def test_clear_set_current_fence_rally_lost_ack(vehicle_factory):
    v = vehicle_factory(speed=1.0)
    link = Link(v.link_port("extra0"))
    items = _items(link, 4)
    assert link.upload(items).type == m.MAV_MISSION_ACCEPTED
    # The final ACK got lost: the client repeats the last item, the vehicle repeats the ACK.
    link.mav.send(items[3])
    assert link.expect("MISSION_ACK").type == m.MAV_MISSION_ACCEPTED
    # Set current -> MISSION_CURRENT with that seq; out of range -> STATUSTEXT, current unchanged.
    link.mav.mission_set_current_send(link.target, 1, 2)
    cur = link.expect("MISSION_CURRENT", cond=lambda c: c.seq == 2)
    assert cur.total == 4 and cur.mission_state == 2  # MISSION_STATE_NOT_STARTED
    link.mav.mission_set_current_send(link.target, 1, 9)
    link.text("set current refused")
    assert link.expect("MISSION_CURRENT").seq == 2
    assert link.command(m.MAV_CMD_DO_SET_MISSION_CURRENT, 1).result == m.MAV_RESULT_ACCEPTED
    link.expect("MISSION_CURRENT", cond=lambda c: c.seq == 1)
    assert link.command(m.MAV_CMD_DO_SET_MISSION_CURRENT, 7).result == m.MAV_RESULT_DENIED
    # Fence and rally: their own lists; empty at first, an empty upload and a clear are accepted, and a
    # mission item sent as a fence or rally item is refused (the item asked for is of the list's type).
    for mt in (m.MAV_MISSION_TYPE_FENCE, m.MAV_MISSION_TYPE_RALLY):
        link.mav.mission_request_list_send(link.target, 1, mt)
        c = link.expect("MISSION_COUNT", cond=lambda c, t=mt: c.mission_type == t)
        assert c.count == 0
        link.mav.mission_count_send(link.target, 1, 0, mt)
        assert link.expect("MISSION_ACK", cond=lambda a, t=mt: a.mission_type == t).type == m.MAV_MISSION_ACCEPTED
        link.mav.mission_count_send(link.target, 1, 3, mt)
        req = link.expect("MISSION_REQUEST_INT", cond=lambda r, t=mt: r.mission_type == t)
        link.mav.mission_item_int_send(link.target, 1, req.seq, 6, 16, 0, 1, 0, 0, 0, float("nan"),
                                       int(LAT * 1e7), int(LON * 1e7), 15.0, mt)
        assert link.expect("MISSION_ACK", cond=lambda a, t=mt: a.mission_type == t).type == m.MAV_MISSION_UNSUPPORTED
        link.mav.mission_clear_all_send(link.target, 1, mt)
        assert link.expect("MISSION_ACK", cond=lambda a, t=mt: a.mission_type == t).type == m.MAV_MISSION_ACCEPTED
    link.text("is not a fence item")
    assert _same(link.download(), items), "fence / rally traffic touched the mission"
    # Clear.
    link.mav.mission_clear_all_send(link.target, 1, 0)
    assert link.expect("MISSION_ACK").type == m.MAV_MISSION_ACCEPTED
    assert link.download() == []
    link.expect("MISSION_CURRENT", cond=lambda c: c.total == 0 and c.mission_state == 1)  # NO_MISSION


def test_wrong_target_ids_are_ignored(vehicle_factory):
    v = vehicle_factory(speed=1.0)
    link = Link(v.link_port("extra0"))
    other = link.target + 7
    link.mav.mission_count_send(other, 1, 3, 0)
    link.mav.mission_count_send(link.target, 42, 3, 0)  # another component of our system
    link.mav.mission_request_list_send(other, 1, 0)
    link.mav.param_request_read_send(other, 1, b"MIS_TAKEOFF_ALT", -1)
    link.mav.param_set_send(other, 1, b"MIS_TAKEOFF_ALT", 9.0, m.MAV_PARAM_TYPE_REAL32)
    link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1, target_system=other, expect_ack=False)
    link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1, target_component=99, expect_ack=False)
    stray = link.recv(["MISSION_REQUEST_INT", "MISSION_COUNT", "PARAM_VALUE", "COMMAND_ACK", "MISSION_ACK"], 1.5)
    assert stray is None, f"answered a message addressed to someone else: {stray}"
    assert link.param_read("MIS_TAKEOFF_ALT").param_value != 9.0
    hb = link.expect("HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1)
    assert not hb.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED


def test_px4_mission_checks_refuse_what_cannot_be_flown(vehicle_factory):
    v = vehicle_factory(speed=1.0)
    link = Link(v.link_port("extra0"))
    home = link.expect("HOME_POSITION", 20.0)
    home_alt = home.altitude / 1000.0
    good = _items(link, 2)
    assert link.upload(good).type == m.MAV_MISSION_ACCEPTED
    wp = link.item(0, LAT, LON, 10.0)
    rtl = _rtl(link, 1)
    cases = [
        ([link.item(0, LAT, LON, 0.0, command=m.MAV_CMD_NAV_TAKEOFF), rtl], m.MAV_MISSION_INVALID_PARAM7,
         "Takeoff altitude below home altitude"),
        ([link.item(0, LAT, LON, home_alt - 2.0, command=m.MAV_CMD_NAV_TAKEOFF, frame=m.MAV_FRAME_GLOBAL_INT), rtl],
         m.MAV_MISSION_INVALID_PARAM7, "Takeoff altitude below home altitude"),
        ([wp, link.item(1, LAT + 1e-4, LON, -5.0)], m.MAV_MISSION_INVALID_PARAM7, "into the ground"),
        ([wp, link.item(1, LAT, LON, 10.0, command=m.MAV_CMD_NAV_TAKEOFF)], m.MAV_MISSION_ERROR,
         "takeoff not first waypoint item"),
        ([wp, link.item(1, LAT, LON, 10.0, frame=m.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT)], m.MAV_MISSION_UNSUPPORTED_FRAME,
         "frame 11"),
        ([wp, link.item(1, 0, 0, 0, command=m.MAV_CMD_DO_JUMP, frame=m.MAV_FRAME_MISSION, p1=7, p2=1)],
         m.MAV_MISSION_INVALID_PARAM1, "DO_JUMP to item 7"),
    ]
    for items, code, why in cases:
        ack = link.upload(items)
        assert ack.type == code, f"{why}: MISSION_ACK {ack.type}, expected {code}"
        link.text(why)
        assert _same(link.download(), good), f"{why}: the stored mission changed"
    # A DO_JUMP loop and an RTL item are PX4 missions: accepted.
    jump = link.item(2, 0, 0, 0, command=m.MAV_CMD_DO_JUMP, frame=m.MAV_FRAME_MISSION, p1=0, p2=3)
    loop = [wp, link.item(1, LAT + 1e-4, LON, 10.0), jump, _rtl(link, 3)]
    assert link.upload(loop).type == m.MAV_MISSION_ACCEPTED
    # A mission that starts with a landing cannot start on the ground (PX4: "starts with landing").
    assert link.upload([link.item(0, LAT, LON, 0.0, command=m.MAV_CMD_NAV_LAND)]).type == m.MAV_MISSION_ACCEPTED
    assert link.command(m.MAV_CMD_MISSION_START).result == m.MAV_RESULT_TEMPORARILY_REJECTED
    link.text("starts with landing")


def _rtl(link, seq):
    return m.MAVLink_mission_item_int_message(link.target, 1, seq, m.MAV_FRAME_MISSION,
                                              m.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0)
