"""Parameter protocol, pure parts: PX4's bytewise encoding, and the server driven by synthetic messages."""

import math
import struct

import pytest

from fcuemu.fcu.mavlink.dialect import mavlink as m
from fcuemu.fcu.mavlink.params import ParamServer, decode, encode
from fcuemu.fcu.params import INT32, REAL32, ParamError, ParamRegistry

_GCS = m.MAVLink(None, srcSystem=245, srcComponent=190)
_RX = m.MAVLink(None, srcSystem=1, srcComponent=1)


def from_gcs(msg):
    """The message as the vehicle would receive it (header: sysid 245, compid 190)."""
    return _RX.decode(bytearray(msg.pack(_GCS)))


class FakeEndpoint:
    def __init__(self):
        self.sent = []

    def send(self, msg):
        self.sent.append(msg)


@pytest.mark.parametrize("value", [0, 1, -1, 2, 21196, 2**31 - 1, -(2**31), 1 << 24, 7])
def test_int32_is_bytewise(value):
    raw, t = encode(value, INT32)
    assert t == m.MAV_PARAM_TYPE_INT32
    assert struct.pack("<f", raw) == struct.pack("<i", value)  # the bits, not the number
    assert decode(raw, t) == value


def test_real32_is_plain_and_other_types_refused():
    raw, t = encode(2.5, REAL32)
    assert (raw, t) == (2.5, m.MAV_PARAM_TYPE_REAL32)
    assert decode(2.5, m.MAV_PARAM_TYPE_REAL32) == 2.5
    assert decode(struct.unpack("<f", struct.pack("<i", 5))[0], m.MAV_PARAM_TYPE_UINT8) == 5
    with pytest.raises(ParamError):
        decode(1.0, m.MAV_PARAM_TYPE_REAL64)


def _server():
    params = ParamRegistry()
    texts = []
    srv = ParamServer(params, lambda sev, text: texts.append(text))
    broadcast = []
    srv.broadcast = broadcast.append
    return params, srv, texts, broadcast


def test_set_echo_and_refusals():
    params, srv, texts, broadcast = _server()
    ep = FakeEndpoint()
    srv.handle(ep, from_gcs(m.MAVLink_param_set_message(1, 1, b"MIS_TAKEOFF_ALT", 7.25, m.MAV_PARAM_TYPE_REAL32)))
    assert params["MIS_TAKEOFF_ALT"] == 7.25
    echo = broadcast.pop()
    assert (echo.param_id, echo.param_value, echo.param_type) == ("MIS_TAKEOFF_ALT", 7.25, m.MAV_PARAM_TYPE_REAL32)
    assert echo.param_index == params.index("MIS_TAKEOFF_ALT") and echo.param_count == len(params)
    cases = [
        (b"MIS_TAKEOFF_ALT", -3.0, m.MAV_PARAM_TYPE_REAL32, 2),
        (b"MIS_TAKEOFF_ALT", 3.0, m.MAV_PARAM_TYPE_INT32, 7),
        (b"MIS_TAKEOFF_ALT", math.nan, m.MAV_PARAM_TYPE_REAL32, 2),
        (b"NAV_DLL_ACT", 1.0, m.MAV_PARAM_TYPE_REAL32, 7),
        (b"NAV_DLL_ACT", encode(77, INT32)[0], m.MAV_PARAM_TYPE_INT32, 2),
    ]
    for name, raw, ptype, code in cases:
        before = params[name.decode()]
        srv.handle(ep, from_gcs(m.MAVLink_param_set_message(1, 1, name, raw, ptype)))
        err = ep.sent.pop()
        assert err.get_type() == "PARAM_ERROR" and err.error == code, (name, raw, ptype)
        assert (err.target_system, err.target_component) == (245, 190)
        assert params[name.decode()] == before
        echo = broadcast.pop()
        assert echo.param_value == encode(before, params.defs[name.decode()].type)[0]
        assert texts[-1].startswith("param set refused")
    srv.handle(ep, from_gcs(m.MAVLink_param_set_message(1, 1, b"NOPE", 1.0, m.MAV_PARAM_TYPE_REAL32)))
    assert ep.sent.pop().error == 1 and not broadcast


def test_read_by_name_and_index_and_paced_list():
    params, srv, texts, _ = _server()
    ep = FakeEndpoint()
    srv.handle(ep, from_gcs(m.MAVLink_param_request_read_message(1, 1, b"NAV_DLL_ACT", -1)))
    v = ep.sent.pop()
    assert v.param_id == "NAV_DLL_ACT" and v.param_type == m.MAV_PARAM_TYPE_INT32
    srv.handle(ep, from_gcs(m.MAVLink_param_request_read_message(1, 1, b"", 3)))
    assert ep.sent.pop().param_id == params.name_at(3)
    srv.handle(ep, from_gcs(m.MAVLink_param_request_read_message(1, 1, b"", 30000)))
    assert ep.sent.pop().get_type() == "PARAM_ERROR"
    srv.handle(ep, from_gcs(m.MAVLink_param_request_list_message(1, 1)))
    ticks = 0
    while srv._listing:
        srv.tick()
        ticks += 1
    assert ticks == math.ceil(len(params) / 8)
    assert [p.param_index for p in ep.sent] == list(range(len(params)))
    assert {p.param_count for p in ep.sent} == {len(params)}


def test_every_parameter_is_documented():
    params = ParamRegistry()
    for name, d in params.defs.items():
        assert d.type in (INT32, REAL32) and len(name) <= 16
        assert d.min <= d.default <= d.max, name
        assert d.description.strip(), f"{name} has no description"
        assert isinstance(d.unit, str)
