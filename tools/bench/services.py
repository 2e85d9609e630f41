"""`fcuemu bench` services: flight-log download (UDP and a 57600 baud radio), FTP burst read, the control
loop's overruns while a download runs. A pymavlink client on the API link (as MAVSDK uses it).

    python -m fcuemu.tools.bench.services [--log-s 30] [--baud 57600]
"""

from __future__ import annotations

import argparse
import os
import struct
import tempfile
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from fcuemu.iolib.wire import API_BASE_PORT  # noqa: E402

from ..vehicle import SimVehicle  # noqa: E402

m = mavutil.mavlink
HDR = struct.Struct("<HBBBBBBI")


def _logged_vehicle(log_s: float, **spec) -> SimVehicle:
    v = SimVehicle(state_dir=tempfile.mkdtemp(prefix="fcuemu-bench-"), speed=1.0, **spec)
    v.start()
    v.run_to(1_500_000)
    v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    v.set_param("COM_DISARM_PRFLT", -1.0)
    v.run_for(log_s)
    v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)
    v.run_for(0.2)
    return v


def _api(v, timeout_s: float = 10.0):
    c = mavutil.mavlink_connection(f"udpin:127.0.0.1:{API_BASE_PORT + v.running.instance}", source_system=245,
                                   source_component=190, dialect="common")
    if c.wait_heartbeat(timeout=timeout_s) is None:
        raise RuntimeError("no heartbeat on the API link")
    return c


def _download(c, sysid: int, timeout_s: float) -> tuple[int, float]:
    c.mav.log_request_list_send(sysid, 1, 0, 0xFFFF)
    e = c.recv_match(type="LOG_ENTRY", blocking=True, timeout=5)
    size, got, t0 = e.size, 0, time.monotonic()
    deadline = t0 + timeout_s
    c.mav.log_request_data_send(sysid, 1, e.id, 0, 0xFFFFFFFF)
    last = time.monotonic()
    while got < size and time.monotonic() < deadline:
        d = c.recv_match(type="LOG_DATA", blocking=True, timeout=1.0)
        if d is None or time.monotonic() - last > 1.0:  # a lost frame: ask again from where we are
            c.mav.log_request_data_send(sysid, 1, e.id, got, 0xFFFFFFFF)
            last = time.monotonic()
            continue
        if d.ofs == got:
            got += d.count
            last = time.monotonic()
    return got, time.monotonic() - t0


def _ftp_read(c, sysid: int, path: str) -> tuple[int, float]:
    seq = [0]

    def req(op, data=b"", offset=0):
        seq[0] += 1
        p = HDR.pack(seq[0], 0, op, len(data), 0, 0, 0, offset) + data
        c.mav.file_transfer_protocol_send(0, sysid, 1, list(p.ljust(251, b"\0")))

    req(4, path.encode() + b"\0")
    r = c.recv_match(type="FILE_TRANSFER_PROTOCOL", blocking=True, timeout=5)
    size = struct.unpack_from("<I", bytes(r.payload), 12)[0]
    got, t0 = 0, time.monotonic()
    req(15, offset=0)
    while got < size:
        r = c.recv_match(type="FILE_TRANSFER_PROTOCOL", blocking=True, timeout=2)
        if r is None:
            req(15, offset=got)
            continue
        _, _, op, n, reqop, burst, _, ofs = HDR.unpack_from(bytes(r.payload))
        if reqop != 15:
            continue
        if op == 128 and ofs == got:
            got += n
        if op == 129 or burst or (op == 128 and ofs != got - n):
            if got < size:
                req(15, offset=got)
    wall = time.monotonic() - t0
    req(1)
    return got, wall


CORE = ("estimator", "estimator_status", "commander", "navigator", "position", "attitude", "mixer", "hil_out")


def _top(c) -> dict:
    """The fcu's task statistics now, read with the MAVLink shell's `top`: name -> (runs, overruns, max us)."""
    c.mav.serial_control_send(10, 2, 0, 0, 4, list(b"top\n".ljust(70, b"\0")))
    out, end = b"", time.monotonic() + 10.0
    while not out.rstrip().endswith(b"nsh>") or b"share%" not in out:
        r = c.recv_match(type="SERIAL_CONTROL", blocking=True, timeout=1.0)
        if time.monotonic() > end:
            raise RuntimeError("no answer from the shell")
        if r is not None:
            out += bytes(r.data[:r.count])
    rows = {}
    for line in out.decode(errors="replace").splitlines():
        f = line.split()
        if len(f) == 10 and f[2].isdigit():
            rows[f[0]] = (int(f[2]), int(f[8]), float(f[6]))
    return rows


def _delta(a: dict, b: dict) -> tuple[int, int]:
    runs = sum(b[t][0] - a[t][0] for t in CORE if t in a and t in b)
    over = sum(b[t][1] - a[t][1] for t in CORE if t in a and t in b)
    return runs, over


def _overruns(v) -> dict:
    v.stop()
    fcu = v.group.children.get("fcu")
    tasks = (fcu.summary or {}).get("tasks", {}) if fcu else {}
    core = ("estimator", "commander", "navigator", "position", "attitude", "mixer", "hil_out")
    return {"core_overruns": sum(tasks.get(t, {}).get("overruns", 0) for t in core),
            "core_runs": sum(tasks.get(t, {}).get("runs", 0) for t in core),
            "transfers_p99_us": tasks.get("transfers", {}).get("p99_us", 0.0),
            "transfers_max_us": tasks.get("transfers", {}).get("max_us", 0.0),
            "ulog_mean_us": tasks.get("ulog", {}).get("mean_us", 0.0),
            "ulog_max_us": tasks.get("ulog", {}).get("max_us", 0.0)}


def log_download_udp(log_s: float = 30.0) -> dict:
    v = _logged_vehicle(log_s)
    try:
        v.resume()
        c = _api(v)
        t0 = _top(c)
        got, wall = _download(c, v.sysid, 120.0)
        t1 = _top(c)
        time.sleep(wall)  # as long again without a download: the baseline
        t2 = _top(c)
        ftp_got, ftp_wall = _ftp_read(c, v.sysid, _log_path(v))
        c.close()
    finally:
        stats = _overruns(v)
    (dl_runs, dl_over), (idle_runs, idle_over) = _delta(t0, t1), _delta(t1, t2)
    return {"log_kB": got / 1e3, "log_kB_s": got / 1e3 / wall, "ftp_kB_s": ftp_got / 1e3 / ftp_wall,
            "core_overrun_pct_download": 100.0 * dl_over / max(1, dl_runs),
            "core_overrun_pct_idle": 100.0 * idle_over / max(1, idle_runs), **stats}


def log_download_radio(log_s: float = 8.0, baud: int = 57600) -> dict:
    v = _logged_vehicle(log_s, api_link_spec=f"baud={baud}")
    try:
        v.resume()
        c = _api(v)
        got, wall = _download(c, v.sysid, 600.0)
        c.close()
    finally:
        stats = _overruns(v)
    return {"log_kB": got / 1e3, "log_kB_s": got / 1e3 / wall, "line_kB_s": baud / 10 / 1e3, "wall_s": wall,
            **stats}


def _log_path(v) -> str:
    from fcuemu.fcu.logger.logger import log_files
    from fcuemu.fcu.storage import StateDir

    (path,) = log_files(StateDir(v.spec.state_dir).log_dir)
    return "/" + os.path.relpath(path, StateDir(v.spec.state_dir).rootfs)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m fcuemu.tools.bench.services")
    p.add_argument("--log-s", type=float, default=30.0, help="vehicle seconds logged for the UDP download")
    p.add_argument("--baud", type=int, default=57600)
    a = p.parse_args(argv)
    print("udp:", log_download_udp(a.log_s), flush=True)
    print(f"{a.baud} baud:", log_download_radio(8.0, a.baud), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
