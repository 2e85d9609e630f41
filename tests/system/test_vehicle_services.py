"""Flight logs, log download, FTP, the shell and calibration on a real vehicle, driven by pymavlink.

MAVSDK's plugins (both bindings) are run by the examples (tests/system/test_examples.py);
here: PX4's answers to hostile and odd input, what persists in the state folder, a
lockstep run's ULog byte for byte, and calibration results against the plant's own biases.
"""

from __future__ import annotations

import os
import struct
import time

import pytest
from pyulog import ULog

from fcuemu.fcu.logger.logger import log_files
from fcuemu.fcu.storage import StateDir
from fcuemu.tools.vehicle import SimVehicle, VehicleError, m

HDR = struct.Struct("<HBBBBBBI")
ACK, NAK = 128, 129


def _fly(v):
    """Arm at 1.5 s, disarm (forced) 1 s later: one short ULog."""
    v.run_to(1_500_000)
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_ACCEPTED
    v.run_for(1.0)
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196) == m.MAV_RESULT_ACCEPTED
    v.run_for(0.2)


class Ftp:
    def __init__(self, v):
        self.v, self.seq = v, 0

    def __call__(self, opcode, data=b"", offset=0, session=0, size=None, seq=None):
        self.seq = (self.seq + 1) & 0xFFFF if seq is None else seq
        size = len(data) if size is None else size
        payload = HDR.pack(self.seq, session, opcode, size, 0, 0, 0, offset) + data
        self.v.conn.mav.file_transfer_protocol_send(0, self.v.sysid, 1, list(payload.ljust(251, b"\0")[:251]))
        r = self.v.recv("FILE_TRANSFER_PROTOCOL", 5.0, lambda x: HDR.unpack_from(bytes(x.payload))[0] ==
                        (self.seq + 1) & 0xFFFF)
        p = bytes(r.payload)
        seq, sess, op, n, req, burst, _, ofs = HDR.unpack_from(p)
        assert req == opcode
        return op, p[12:12 + n]


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    state = str(tmp_path_factory.mktemp("state"))
    with SimVehicle(state_dir=state, seed=2) as v:
        _fly(v)
        v.resume()
        yield v, StateDir(state)


def test_log_protocol_lists_serves_and_ignores_what_px4_ignores(flown):
    v, state = flown
    (path,) = log_files(state.log_dir)
    data = open(path, "rb").read()
    v.conn.mav.log_request_list_send(v.sysid, 1, 0, 0xFFFF)
    e = v.recv("LOG_ENTRY")
    assert (e.id, e.num_logs, e.last_log_num, e.size) == (0, 1, 0, len(data))
    v.conn.mav.log_request_data_send(v.sysid, 1, 7, 0, 90)  # never listed: ignored
    with pytest.raises(VehicleError):
        v.recv("LOG_DATA", 0.5)
    v.conn.mav.log_request_data_send(v.sysid, 1, 0, len(data) + 1000, 90)  # past the end: one empty packet
    assert v.recv("LOG_DATA").count == 0
    got = bytearray()
    v.conn.mav.log_request_data_send(v.sysid, 1, 0, 0, 0xFFFFFFFF)
    while len(got) < len(data):
        d = v.recv("LOG_DATA")
        assert d.ofs == len(got)
        got += bytes(d.data[:d.count])
    assert bytes(got) == data
    ULog(path)  # the file the vehicle serves is a complete ULog


def test_ftp_naks_hostile_requests_as_px4_and_stays_inside_its_root(flown):
    v, state = flown
    ftp = Ftp(v)
    os.symlink("/etc", os.path.join(state.rootfs, "evil"))
    op, data = ftp(3, b"/\0")
    assert op == ACK and data.split(b"\0")[0] == b"Dfs"  # the link is never listed
    for path in (b"../..", b"/fs/../../etc", b"evil", b"evil/passwd"):
        assert ftp(3, path + b"\0") == (NAK, bytes((9,))), path  # FILE_PROTECTED
        assert ftp(4, path + b"\0") == (NAK, bytes((9,))), path
    assert ftp(3, b"/", size=250) == (NAK, bytes((3,)))  # INVALID_DATA_SIZE
    assert ftp(99) == (NAK, bytes((7,)))  # UNKNOWN_COMMAND
    assert ftp(5, offset=0) == (NAK, bytes((4,)))  # read without a session: INVALID_SESSION
    assert ftp(4, b"/fs/microsd/nope\0") == (NAK, bytes((10,)))  # FILE_NOT_FOUND
    op, data = ftp(4, b"/fs/microsd/params\0")
    assert op == ACK and struct.unpack("<I", data)[0] == os.path.getsize(state.params_file)
    assert ftp(4, b"/fs/microsd/params\0") == (NAK, bytes((5,)))  # one session: NO_SESSIONS_AVAILABLE
    assert ftp(5, offset=0xFFFFFFFF) == (NAK, bytes((6,)))  # EOF
    assert ftp(7, b"x", offset=0)[0] == NAK  # a read-only session takes no writes
    assert ftp(1)[0] == ACK
    assert ftp(8, b"/fs/microsd/params\0") == (NAK, bytes((9,)))  # the parameter file is protected
    assert ftp(6, b"/fs/microsd/big\0")[0] == ACK
    op, data = ftp(7, b"y", offset=100 * 1024 * 1024)
    assert op == NAK and data[0] == 2  # FAIL_ERRNO (EFBIG): no 100 MB file
    seq = ftp.seq + 1
    first = ftp(7, b"abc", offset=0, seq=seq)
    assert ftp(7, b"abc", offset=0, seq=seq) == first  # a retransmission: the same answer, not a second write
    assert ftp(1)[0] == ACK and open(os.path.join(state.storage, "big"), "rb").read() == b"abc"
    # MAVProxy asks for the parameters as a file; a query PX4 refuses gets a NAK at once (it falls back).
    assert ftp(4, b"@PARAM/param.pck?start=99999\0")[0] == NAK


def test_param_pck_holds_every_parameter_as_param_value_says(flown):
    v, _ = flown
    ftp = Ftp(v)
    op, data = ftp(4, b"@PARAM/param.pck?withdefaults=1\0")
    assert op == ACK
    size, blob = struct.unpack("<I", data)[0], bytearray()
    while len(blob) < size:
        op, chunk = ftp(5, offset=len(blob))
        assert op == ACK
        blob += chunk
    ftp(1)
    magic, n, total = struct.unpack_from("<HHH", blob)
    assert magic == 0x671C and n == total
    values, i, prev = {}, 6, b""
    while i < len(blob):
        if blob[i] == 0:
            i += 1
            continue
        t, lens = blob[i], blob[i + 1]
        common, nlen = lens & 0xF, (lens >> 4) + 1
        name = prev[:common] + bytes(blob[i + 2:i + 2 + nlen])
        fmt = "<i" if t & 0xF == 3 else "<f"
        values[name.decode()] = struct.unpack_from(fmt, blob, i + 2 + nlen)[0]
        i += 2 + nlen + (8 if t & 0x10 else 4)
        prev = name
    assert len(values) == n
    assert values["MPC_XY_VEL_MAX"] == pytest.approx(12.0)
    assert values["NAV_DLL_ACT"] == 0 and values["MAV_SYS_ID"] == 1


def _shell(v, text, device=10, flags=2, count=None):
    data = text.encode()
    v.conn.mav.serial_control_send(device, flags, 0, 0, len(data) if count is None else count,
                                   list(data.ljust(70, b"\0")[:70]))
    out, end = b"", time.monotonic() + 5.0
    while time.monotonic() < end:
        try:
            r = v.recv("SERIAL_CONTROL", 0.5)
        except VehicleError:
            if out.endswith(b"nsh> "):
                break
            continue
        assert r.flags & 1 and r.device == 10  # REPLY from the shell
        out += bytes(r.data[:r.count])
    return out.decode()


def test_shell_commands_and_odd_input(flown):
    v, state = flown
    assert "command not found" in _shell(v, "nosuchthing\n")
    assert "out of range" in _shell(v, "param set MPC_XY_VEL_MAX 999\n")
    assert "NAV_DLL_ACT: curr: 0 -> new: 2" in _shell(v, "param set NAV_DLL_ACT 2\n")
    out = _shell(v, "listener vehicle_local_position\n")
    assert "TOPIC: vehicle_local_position" in out and "xy_valid: True" in out
    assert "ulog" in _shell(v, "top\n")
    assert _shell(v, "help\n", count=255).count("nsh> ") >= 1  # a count beyond the data is clamped
    v.conn.mav.serial_control_send(1, 2, 0, 0, 5, list(b"help\n".ljust(70, b"\0")))  # not the shell device
    with pytest.raises(VehicleError):
        v.recv("SERIAL_CONTROL", 0.5)


def test_state_persists_across_a_restart(flown):
    """After the vehicle above is gone: a new one on the same folder has its parameters and its log."""
    v, state = flown
    v.stop()
    with SimVehicle(state_dir=state.path, seed=2) as w:
        w.resume()
        w.conn.mav.param_request_read_send(w.sysid, 1, b"NAV_DLL_ACT", -1)
        p = w.recv("PARAM_VALUE", 5.0, lambda x: x.param_id == "NAV_DLL_ACT")
        assert struct.unpack("<i", struct.pack("<f", p.param_value))[0] == 2  # set through the shell before
        w.conn.mav.log_request_list_send(w.sysid, 1, 0, 0xFFFF)
        assert w.recv("LOG_ENTRY").num_logs == 1
        w.conn.mav.log_erase_send(w.sysid, 1)
        w.conn.mav.log_request_list_send(w.sysid, 1, 0, 0xFFFF)
        e = w.recv("LOG_ENTRY")
        assert (e.num_logs, e.size) == (0, 0) and not log_files(state.log_dir)  # PX4: one entry saying none


def _content(path):
    """A ULog's content but for what the system id (1 + the instance the launcher picked) puts in it."""
    log = ULog(path)
    data = {}
    for d in log.data_list:
        data[d.name] = {k: v.tobytes() for k, v in d.data.items() if k != "system_id"}
    params = {k: v for k, v in log.initial_parameters.items() if k != "MAV_SYS_ID"}
    return data, params, [(m.timestamp, m.message) for m in log.logged_messages], log.start_timestamp


def test_a_lockstep_flight_writes_the_same_ulog_every_time(tmp_path):
    logs = []
    for k in range(2):
        state = StateDir(str(tmp_path / f"s{k}"))
        with SimVehicle(state_dir=state.path, seed=5) as v:
            _fly(v)
        (path,) = log_files(state.log_dir)
        logs.append(_content(path))
    assert len(logs[0][0]["sensor_combined"]["timestamp"]) > 200 * 8
    assert logs[0] == logs[1]


def test_calibration_finds_the_plants_sensor_offsets(tmp_path):
    """Gyro and accelerometer calibration over MAVLink, against the biases the simulated IMU has for this seed."""
    from fcuemu.sim.airframe import load_airframe
    from fcuemu.sim.plant import Plant, PlantConfig

    plant = Plant(load_airframe("luukkonen"), PlantConfig(seed=4))
    with SimVehicle(state_dir=str(tmp_path / "s"), seed=4) as v:
        v.run_for(1.0)
        assert v.command(m.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 1) == m.MAV_RESULT_UNSUPPORTED  # baro
        for params, sensor in (((1,), "gyro"), ((0, 0, 0, 0, 1), "accel")):
            assert v.command(m.MAV_CMD_PREFLIGHT_CALIBRATION, *params) == m.MAV_RESULT_ACCEPTED
            assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_TEMPORARILY_REJECTED
            assert v.command(m.MAV_CMD_PREFLIGHT_CALIBRATION, *params) == m.MAV_RESULT_TEMPORARILY_REJECTED
            v.run_until(lambda v: any(f"calibration done: {sensor}" in t[2] for t in v.texts()), 60)
        got = {}
        for name in ("CAL_GYRO0_XOFF", "CAL_GYRO0_ZOFF", "CAL_ACC0_XOFF", "CAL_ACC0_YOFF", "CAL_ACC0_ZOFF"):
            v.conn.mav.param_request_read_send(v.sysid, 1, name.encode(), -1)
            got[name] = v.recv("PARAM_VALUE", 5.0, lambda x, n=name: x.param_id == n).param_value
    gyro, acc = plant._imu.gyro.bias, plant._imu.accel.bias
    assert got["CAL_GYRO0_XOFF"] == pytest.approx(gyro[0], abs=5e-4)
    assert got["CAL_GYRO0_ZOFF"] == pytest.approx(gyro[2], abs=5e-4)
    for i, a in enumerate("XYZ"):  # within the bias's random walk over the calibration
        assert got[f"CAL_ACC0_{a}OFF"] == pytest.approx(acc[i], abs=0.01)
