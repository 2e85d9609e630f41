"""The services' handlers alone, on a firmware without processes: hostile input never raises, answers as PX4."""

import math
import struct

from pymavlink.dialects.v20 import common as mavlink

from fcuemu.fcu.mavlink.endpoint import Endpoint
from fcuemu.fcu.mavlink.ftp_param import pack
from fcuemu.fcu.mavlink.vehicle import VehicleInterface
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.sensors.calfit import accel_offsets_scales, mag_ellipsoid, side_of, G
from fcuemu.fcu.storage import StateDir
from fcuemu.tools.mil import MilVehicle


class _Sink:
    datagram = True
    description = "sink"

    def __init__(self):
        self.sent = []

    def send(self, data):
        self.sent.append(data)

    def recv(self):
        return b""

    def fileno(self):
        return -1


def _vehicle(tmp_path):
    v = MilVehicle("luukkonen", seed=1, log=False)
    sink = _Sink()
    ep = Endpoint("gcs", sink, 1)
    vi = VehicleInterface(v.fw, [ep], sysid=1, state=StateDir(str(tmp_path)).create())
    return v, vi, ep, sink


def _replies(sink, kind):
    p = mavlink.MAVLink(None)
    out = []
    for data in sink.sent:
        for msg in p.parse_buffer(data) or []:
            if msg.get_type() == kind:
                out.append(msg)
    sink.sent.clear()
    return out


def test_calibration_command_with_hostile_parameters_never_raises(tmp_path):
    v, vi, ep, sink = _vehicle(tmp_path)
    for params in ((math.inf, 0, 0, 0, 0, 0, 0), (math.nan,) * 7, (1e38, -1e38, 0, 0, 0, 0, 0), (0, 0, 0, 0, 7, 0, 0)):
        msg = mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, 0, *params)
        r = vi.services.calibration.command(msg, 0)
        assert r.code in (0, 3), params  # accepted as a cancel (nothing to cancel) or unsupported
    assert not vi.services.calibration.running


def test_ftp_handler_survives_garbage_payloads(tmp_path):
    v, vi, ep, sink = _vehicle(tmp_path)
    import random

    rng = random.Random(7)
    ftp = vi.services.ftp
    for k in range(3000):
        payload = bytes(rng.randrange(256) for _ in range(251))
        if k % 3 == 0:  # plausible opcodes with garbage around them
            payload = payload[:3] + bytes((rng.randrange(17),)) + payload[4:]
        ftp.handle(ep, mavlink.MAVLink_file_transfer_protocol_message(0, 1, 1, payload))
        for _ in range(3):
            vi.services.task_transfers(k)
    replies = _replies(sink, "FILE_TRANSFER_PROTOCOL")
    assert replies and all(bytes(r.payload)[3] in (128, 129) for r in replies)
    assert not any(p.name not in ("rootfs", "signing.json") for p in tmp_path.iterdir())  # nothing left the root


def test_param_pck_entries_decode_and_respect_block_boundaries():
    params = ParamRegistry()
    data = pack(params, "@PARAM/param.pck?withdefaults=1")
    assert struct.unpack_from("<HHH", data) == (0x671C, len(params), len(params))
    assert pack(params, "@PARAM/param.pck?start=5&count=3")[2:4] == struct.pack("<H", 3)
    for bad in ("@PARAM/param.pck?start=100000", "@PARAM/param.pck?nonsense=1", "@PARAM/param.pck?withdefaults=2",
                "@PARAM/param.pck?start=-1"):
        assert pack(params, bad) is None, bad


def test_the_fits_recover_offsets_and_scales():
    off, scale = (0.1, -0.2, 0.3), (1.02, 0.98, 1.01)
    means = {}
    for side, (axis, sign) in (("back", (0, 1)), ("front", (0, -1)), ("left", (1, 1)), ("right", (1, -1)),
                               ("up", (2, 1)), ("down", (2, -1))):
        true = [sign * G if i == axis else 0.0 for i in range(3)]
        means[side] = [t / k + o for t, k, o in zip(true, scale, off)]
        assert side_of(means[side]) == side
    got_off, got_scale = accel_offsets_scales(means)
    assert all(abs(a - b) < 1e-9 for a, b in zip(got_off, off))
    assert all(abs(a - b) < 1e-9 for a, b in zip(got_scale, scale))
    pts = []
    for i in range(40):
        for j in range(12):
            th, ph = math.pi * (i + 0.5) / 40, 2 * math.pi * j / 12
            u = (math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th))
            pts.append([0.48 * u[k] / (1.1, 0.9, 1.0)[k] + (0.05, -0.02, 0.1)[k] for k in range(3)])
    c, s, rms = mag_ellipsoid(pts)
    assert all(abs(a - b) < 1e-6 for a, b in zip(c, (0.05, -0.02, 0.1))) and rms < 1e-6
    assert abs(s[0] / s[1] - 1.1 / 0.9) < 1e-6
