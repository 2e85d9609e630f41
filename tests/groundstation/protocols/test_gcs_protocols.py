"""The protocol clients against a fake vehicle that loses frames on demand: retries, gap filling, refusals."""

import math
import struct
import time

import pytest

from fcuemu.groundstation.files.planfile import MissionItem
from fcuemu.groundstation.protocols.commands import CommandClient
from fcuemu.groundstation.protocols.mission import MissionClient, MissionError
from fcuemu.groundstation.protocols.params import ParamClient, ParamError
from pymavlink.dialects.v20 import common as m

ITEMS = [MissionItem(22, 3, 0, 0, 0, math.nan, 47.397742, 8.545594, 5),
         MissionItem(16, 3, 0, 2, 0, math.nan, 47.397787, 8.545661, 5),
         MissionItem(178, 2, 1, 4, -1, 0, 0, 0, 0),
         MissionItem(21, 3, 0, 0, 0, math.nan, 47.397742, 8.545594, 0)]


def test_gcs_command_retransmits_with_confirmation(gcs_link):
    v, link = gcs_link()
    v.drop_once.add(("ACK", m.MAV_CMD_COMPONENT_ARM_DISARM))
    res = CommandClient(link, per_try_s=0.2).long(m.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
    assert res.ok and res.attempts == 2
    assert [c for c in v.seen_commands if c[0] == m.MAV_CMD_COMPONENT_ARM_DISARM] == [(400, 0), (400, 1)]


def test_gcs_command_refusal_carries_reason(gcs_link):
    v, link = gcs_link()
    v.command_results[m.MAV_CMD_NAV_TAKEOFF] = m.MAV_RESULT_TEMPORARILY_REJECTED
    v.command_texts[m.MAV_CMD_NAV_TAKEOFF] = "Takeoff denied: vehicle not armed"
    res = CommandClient(link).long(m.MAV_CMD_NAV_TAKEOFF)
    assert not res.ok and res.result_name == "TEMPORARILY_REJECTED" and res.attempts == 1
    assert res.reason == "Takeoff denied: vehicle not armed"


def test_gcs_command_without_answer_gives_up(gcs_link):
    v, link = gcs_link()
    cmd = CommandClient(link, per_try_s=0.1, retries=2)
    orig = v.send  # drop every ACK of this command

    def send(msg, key=None):
        if key == ("ACK", 12345):
            return
        orig(msg, key)

    v.send = send
    t0 = time.monotonic()
    res = cmd.long(12345)
    assert res.result is None and res.attempts == 3 and res.result_name == "NO_ANSWER"
    assert time.monotonic() - t0 < 1.5


def test_gcs_mission_upload_survives_lost_frames(gcs_link):
    v, link = gcs_link()
    v.drop_once |= {("REQ", 0), ("REQ", 2)}  # the vehicle's first request for 0 and for 2 get lost
    v.drop_once.add(("ITEM_IN", 1))  # and our first item 1 never arrives
    client = MissionClient(link, per_try_s=0.2)
    info = client.upload(ITEMS)
    assert info["count"] == 4 and info["retries"] >= 3
    assert [it.command for it in v.mission] == [22, 16, 178, 21]
    got = v.mission[1]
    assert (got.x, got.y, got.frame) == (473977870, 85456610, 3) and math.isnan(got.param4)


def test_gcs_mission_upload_refused_reports_mission_result(gcs_link):
    v, link = gcs_link()
    v.mission_ack_result = m.MAV_MISSION_UNSUPPORTED_FRAME
    with pytest.raises(MissionError) as e:
        MissionClient(link, per_try_s=0.2).upload(ITEMS)
    assert e.value.result_name == "UNSUPPORTED_FRAME" and "frame 7" in e.value.reason and not e.value.timeout


def test_gcs_mission_download_retries_and_acks(gcs_link):
    v, link = gcs_link()
    client = MissionClient(link, per_try_s=0.2)
    client.upload(ITEMS)
    v.drop_once |= {("COUNT_OUT",), ("ITEM", 2)}
    items = client.download()
    assert len(items) == 4 and all(a.same_as(b) for a, b in zip(items, ITEMS))
    assert client.stats["retries"] >= 2
    deadline = time.monotonic() + 2
    while time.monotonic() < deadline and not any(x.get_type() == "MISSION_ACK" for x in v.received):
        time.sleep(0.02)
    assert any(x.get_type() == "MISSION_ACK" and x.type == 0 for x in v.received)
    client.clear()
    assert v.mission == [] and client.download() == []


def test_gcs_mission_upload_times_out_when_the_vehicle_never_asks(gcs_link):
    v, link = gcs_link()
    orig = v.send
    v.send = lambda msg, key=None: None if (key and key[0] == "REQ") else orig(msg, key)
    t0 = time.monotonic()
    with pytest.raises(MissionError) as e:
        MissionClient(link, per_try_s=0.1, retries=3).upload(ITEMS)
    assert e.value.timeout and "first item request" in str(e.value)
    assert time.monotonic() - t0 < 2.0
    counts = [x for x in v.received if x.get_type() == "MISSION_COUNT"]
    assert len(counts) == 4  # first + 3 retries


def test_gcs_param_list_fills_gaps_by_index(gcs_link):
    v, link = gcs_link(n_params=60)
    v.drop_once |= {("PARAM_VALUE", 3), ("PARAM_VALUE", 17), ("PARAM_VALUE", 59)}
    seen = []
    params = ParamClient(link).fetch_all(progress=lambda d, n: seen.append((d, n)), stall_s=0.2)
    assert len(params) == 60 and sorted(v.by_index_requests) == [3, 17, 59]
    assert seen[-1] == (60, 60)
    assert params["P_INT_03"].value == 3 and isinstance(params["P_INT_03"].value, int)
    assert params["P_REAL_04"].value == 1.0


def test_gcs_param_set_is_exact_for_every_int32(gcs_link):
    v, link = gcs_link()
    pc = ParamClient(link)
    for value in (0x7F800001, -8388607, 2**31 - 1, -1):  # some are NaN patterns as floats
        p = pc.set("P_INT_01", value)
        assert p.value == value and v.params["P_INT_01"][0] == struct.pack("<i", value)
    p = pc.set("P_REAL_00", "0.1")
    assert p.value == struct.unpack("<f", struct.pack("<f", 0.1))[0]
    with pytest.raises(ParamError, match="PARAM_ERROR"):
        pc.read("NOPE")
