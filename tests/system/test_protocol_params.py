"""Parameter protocol edges against a real vehicle (fcu/mavlink/params.py), and persistence under kill -9.

Bytewise INT32 encoding, the full list with indices and count, reads by index, refused
sets (out of range, wrong type, unknown) answered with PARAM_ERROR + the unchanged value +
a STATUSTEXT, and a parameter file that survives kill -9 in the middle of rapid sets.
"""

import json
import os
import pathlib
import signal
import struct
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from protocol_link import Link, m  # noqa: E402

REAL32, INT32 = m.MAV_PARAM_TYPE_REAL32, m.MAV_PARAM_TYPE_INT32


def _i2f(i: int) -> float:
    return struct.unpack("<f", struct.pack("<i", i))[0]


def _f2i(f: float) -> int:
    return struct.unpack("<i", struct.pack("<f", f))[0]


def test_list_read_set_and_refusals(vehicle_factory):
    v = vehicle_factory(speed=1.0)
    link = Link(v.link_port("extra0"))
    # The whole list: every index once, one count, PX4 names present, types INT32 / REAL32 only.
    link.mav.param_request_list_send(link.target, 1)
    seen = {}
    count = None
    deadline = time.monotonic() + 15.0
    while count is None or len(seen) < count:
        assert time.monotonic() < deadline, f"list incomplete: {len(seen)} of {count}"
        p = link.expect("PARAM_VALUE", 3.0)
        count = p.param_count if count is None else count
        assert p.param_count == count
        assert p.param_type in (REAL32, INT32)
        seen[p.param_index] = (p.param_id, p.param_type, p.param_value)
    assert sorted(seen) == list(range(count))
    names = {n for n, _, _ in seen.values()}
    for name in ("MIS_TAKEOFF_ALT", "RTL_RETURN_ALT", "MPC_XY_VEL_MAX", "MPC_Z_VEL_MAX_UP", "MC_ROLL_P",
                 "MC_ROLLRATE_P", "COM_DL_LOSS_T", "NAV_DLL_ACT", "COM_OF_LOSS_T", "BAT_LOW_THR"):
        assert name in names, name
    # Read by index gives the same parameter.
    idx = next(i for i, (n, _, _) in seen.items() if n == "NAV_DLL_ACT")
    link.mav.param_request_read_send(link.target, 1, b"", idx)
    p = link.expect("PARAM_VALUE", cond=lambda p: p.param_index == idx)
    assert p.param_id == "NAV_DLL_ACT" and p.param_type == INT32

    # INT32 is bytewise: the float field carries the integer's bits.
    link.param_set("NAV_DLL_ACT", _i2f(3), INT32)
    p = link.expect("PARAM_VALUE", cond=lambda p: p.param_id == "NAV_DLL_ACT")
    assert p.param_type == INT32 and _f2i(p.param_value) == 3
    # REAL32 round-trips bit-identically.
    link.param_set("MIS_TAKEOFF_ALT", 7.3, REAL32)
    p = link.expect("PARAM_VALUE", cond=lambda p: p.param_id == "MIS_TAKEOFF_ALT")
    assert p.param_value == struct.unpack("<f", struct.pack("<f", 7.3))[0]

    # Refusals: PARAM_ERROR to us, then the unchanged value, and a STATUSTEXT why.
    refusals = [
        ("MIS_TAKEOFF_ALT", -5.0, REAL32, 2, "out of range"),          # MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
        ("MIS_TAKEOFF_ALT", _i2f(4), INT32, 7, "set as MAV_PARAM_TYPE"),  # TYPE_MISMATCH
        ("NAV_DLL_ACT", 2.0, REAL32, 7, "set as MAV_PARAM_TYPE"),
        ("NAV_DLL_ACT", _i2f(99), INT32, 2, "out of range"),
        ("COM_OF_LOSS_T", float("nan"), REAL32, 2, "not a finite number"),
    ]
    for name, raw, ptype, code, why in refusals:
        before = link.param_read(name)
        link.param_set(name, raw, ptype)
        err = link.expect("PARAM_ERROR", cond=lambda e, n=name: e.param_id == n)
        assert err.error == code and err.target_system == 255, (name, err)
        echo = link.expect("PARAM_VALUE", cond=lambda p, n=name: p.param_id == n)
        assert echo.param_type == before.param_type
        assert struct.pack("<f", echo.param_value) == struct.pack("<f", before.param_value), name
        link.text(why)
    link.param_set("NO_SUCH_PARAM", 1.0, REAL32)
    assert link.expect("PARAM_ERROR").error == 1  # DOES_NOT_EXIST
    link.mav.param_request_read_send(link.target, 1, b"NO_SUCH_PARAM", -1)
    assert link.expect("PARAM_ERROR").error == 1
    link.mav.param_request_read_send(link.target, 1, b"", 30000)
    assert link.expect("PARAM_ERROR").error == 1


def _rapid_sets_then_kill(v, start: float, n: int, kill_after: int):
    """Fire `n` increasing MIS_TAKEOFF_ALT sets without waiting; kill -9 the fcu after `kill_after` echoes."""
    link = Link(v.link_port("extra0"))
    values = [start + 0.5 * k for k in range(n)]
    echoed = []
    for k, val in enumerate(values):
        link.param_set("MIS_TAKEOFF_ALT", val, REAL32)
        if k % 4 == 3:  # collect echoes as they come
            while True:
                p = link.recv("PARAM_VALUE", 0.01, lambda p: p.param_id == "MIS_TAKEOFF_ALT")
                if p is None:
                    break
                echoed.append(p.param_value)
        if len(echoed) >= kill_after:
            break
    while len(echoed) < kill_after:
        echoed.append(link.expect("PARAM_VALUE", 5.0, lambda p: p.param_id == "MIS_TAKEOFF_ALT").param_value)
    os.kill(v.group.children["fcu"].pid, signal.SIGKILL)
    v.group.children["fcu"].proc.wait(timeout=5)
    link.close()
    return values, echoed


def test_params_file_survives_kill9_during_rapid_sets(vehicle_factory, tmp_path):
    path = tmp_path / "params.json"
    start = 10.0
    for round_ in range(2):
        v = vehicle_factory(speed=1.0, params_file=str(path))
        if round_:
            # The file written before the kill loads: the vehicle starts with the surviving value.
            link = Link(v.link_port("extra0"))
            assert link.param_read("MIS_TAKEOFF_ALT").param_value == survived
            link.close()
        values, echoed = _rapid_sets_then_kill(v, start, 200, kill_after=40 + 37 * round_)
        data = json.loads(path.read_text())  # never torn: parses after every kill
        assert data["format"] == "fcuemu-params-1"
        survived = data["params"]["MIS_TAKEOFF_ALT"]
        assert survived in values, f"{survived} was never set"
        # Nothing acknowledged is lost: the file holds the last echoed value or a later set.
        assert survived >= max(echoed), f"file has {survived}, but {max(echoed)} had been acknowledged"
        start = values[-1] + 1.0
