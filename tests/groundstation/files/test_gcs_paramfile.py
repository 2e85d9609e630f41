"""Parameter encoding (PX4 bytewise, C cast) and parameter files."""

import struct

import pytest

from fcuemu.groundstation.files import paramfile as pf


@pytest.mark.parametrize("value", [0, 1, -1, 2, 21196, 2**31 - 1, -(2**31), 0x7F800001, -8388607])
def test_gcs_bytewise_int32_round_trip_is_exact(value):
    raw = pf.encode_bytes(value, pf.MAV_PARAM_TYPE_INT32, bytewise=True)
    assert raw == struct.pack("<i", value)  # the integer's own bytes in the float field
    assert pf.decode_bytes(raw, pf.MAV_PARAM_TYPE_INT32, bytewise=True) == value


def test_gcs_bytewise_small_types_and_c_cast():
    assert pf.encode_bytes(200, pf.MAV_PARAM_TYPE_UINT8) == b"\xc8\x00\x00\x00"
    assert pf.decode_bytes(b"\xff\xff\x00\x00", pf.MAV_PARAM_TYPE_INT16) == -1
    raw = pf.encode_bytes(7, pf.MAV_PARAM_TYPE_INT32, bytewise=False)  # ArduPilot: the number as a float
    assert struct.unpack("<f", raw)[0] == 7.0
    assert pf.decode_bytes(raw, pf.MAV_PARAM_TYPE_INT32, bytewise=False) == 7
    with pytest.raises(ValueError, match="does not fit"):
        pf.encode_bytes(300, pf.MAV_PARAM_TYPE_UINT8)


def test_gcs_real32_and_int_decoding_differs():
    raw = struct.pack("<i", 5)
    assert pf.decode_bytes(raw, pf.MAV_PARAM_TYPE_INT32) == 5
    assert 0 < pf.decode_bytes(raw, pf.MAV_PARAM_TYPE_REAL32) < 1e-40  # what a naive client shows
    assert pf.decode_bytes(struct.pack("<f", 2.5), pf.MAV_PARAM_TYPE_REAL32) == 2.5


def test_gcs_coerce_and_compare():
    assert pf.coerce("3", pf.MAV_PARAM_TYPE_INT32) == 3
    assert pf.coerce("3.0", pf.MAV_PARAM_TYPE_INT32) == 3
    with pytest.raises(ValueError, match="not an integer"):
        pf.coerce("1.5", pf.MAV_PARAM_TYPE_INT32)
    with pytest.raises(ValueError, match="not a number"):
        pf.coerce("abc", pf.MAV_PARAM_TYPE_REAL32)
    assert pf.same_value(0.1, pf.to_float32(0.1), pf.MAV_PARAM_TYPE_REAL32)
    assert not pf.same_value(0.1, 0.1000001, pf.MAV_PARAM_TYPE_REAL32)
    assert pf.format_value(pf.to_float32(0.1), pf.MAV_PARAM_TYPE_REAL32) == "0.1"
    assert pf.format_value(pf.to_float32(1 / 3), pf.MAV_PARAM_TYPE_REAL32) == "0.33333334"


def test_gcs_qgc_params_file_round_trip():
    entries = [pf.ParamEntry("MPC_XY_P", pf.to_float32(0.95), 9), pf.ParamEntry("NAV_DLL_ACT", 2, 6),
               pf.ParamEntry("ATT_BIAS_MAX", pf.to_float32(0.05), 9)]
    text = pf.write_qgc(entries, sysid=3, compid=1, header="Stack: PX4")
    assert "# Vehicle-Id Component-Id Name Value Type" in text
    assert "3\t1\tNAV_DLL_ACT\t2\t6" in text.splitlines()
    back = {e.name: e for e in pf.parse(text)}
    assert back["NAV_DLL_ACT"] == pf.ParamEntry("NAV_DLL_ACT", 2, 6)
    assert pf.to_float32(back["MPC_XY_P"].value) == pf.to_float32(0.95) and back["MPC_XY_P"].ptype == 9


def test_gcs_other_param_file_formats():
    e = pf.parse("# MAVProxy\nMPC_XY_P 0.9\nNAV_DLL_ACT,2\n")
    assert e == [pf.ParamEntry("MPC_XY_P", 0.9, None), pf.ParamEntry("NAV_DLL_ACT", 2, None)]
    j = pf.parse('{"format": "fcuemu-params-1", "params": {"MIS_TAKEOFF_ALT": 3.5, "NAV_DLL_ACT": 1}}')
    assert {x.name: x.value for x in j} == {"MIS_TAKEOFF_ALT": 3.5, "NAV_DLL_ACT": 1}
    with pytest.raises(pf.ParamFileError, match="expected"):
        pf.parse("A B C\n", "x.params")
    with pytest.raises(pf.ParamFileError, match="not an integer"):
        pf.parse("1\t1\tNAV_DLL_ACT\t2.5\t6\n")


def test_gcs_param_diff():
    vehicle = {"A": (1, 6), "B": (pf.to_float32(0.2), 9), "C": (3, 6)}
    entries = [pf.ParamEntry("A", 1, 6), pf.ParamEntry("B", 0.2, 9), pf.ParamEntry("C", 4, None),
               pf.ParamEntry("Z", 1, 6), pf.ParamEntry("A", 1.5, None)]
    d = pf.diff(vehicle, entries)
    assert [x["name"] for x in d] == ["C", "Z", "A"]
    assert d[1]["note"] == "not on the vehicle" and d[2]["note"] == "type mismatch"


def test_gcs_param_pattern_matching():
    assert pf.matches("MPC_XY_P", "MPC")  # prefix
    assert pf.matches("MPC_XY_P", "mpc_*_p")  # wildcard, case-insensitive
    assert not pf.matches("MC_ROLL_P", "MPC*")
    assert pf.matches("ANY", None)
