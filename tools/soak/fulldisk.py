"""A full disk under a running vehicle: parameters, keys and logs, and a ground station's mission file.

The disk: a small tmpfs mounted for the purpose when this user may (`mount -t tmpfs`, root), and
filled with a filler file; otherwise RLIMIT_FSIZE on the processes (`prlimit`), which makes every
write past the limit fail with EFBIG (the fcu ignores SIGXFSZ, see tools/child.py; so does gcs).
`mode` says which was used; FCUEMU_SOAK_DISK=rlimit chooses the second where the first would work.
"""

from __future__ import annotations

import contextlib
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from fcuemu.fcu.params.registry import all_definitions, read_param_file, to_float32  # noqa: E402

from .writes import PARAM, _logs_whole, _setup_signing, _trusted_vehicle  # noqa: E402

TMPFS_BYTES = 4 << 20


@contextlib.contextmanager
def small_disk():
    """(directory, mode): a tmpfs of TMPFS_BYTES if it can be mounted, else a plain directory ("rlimit")."""
    d = tempfile.mkdtemp(prefix="fcuemu-soak-disk-")
    mounted = os.environ.get("FCUEMU_SOAK_DISK") != "rlimit" and subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={TMPFS_BYTES}", "tmpfs", d], capture_output=True).returncode == 0
    try:
        yield d, (f"tmpfs of {TMPFS_BYTES >> 20} MiB" if mounted else "RLIMIT_FSIZE")
    finally:
        if mounted:
            subprocess.run(["umount", "-l", d], capture_output=True)
        shutil.rmtree(d, ignore_errors=True)


def fill(d: str) -> str:
    """Fill the tmpfs under `d` to the last byte; returns the filler's path (delete it for room)."""
    path = os.path.join(d, "filler")
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    try:
        for size in (65536, 4096, 1):  # to the last byte
            while True:
                try:
                    if os.write(fd, b"\0" * size) < size:
                        break
                except OSError:
                    break
    finally:
        os.close(fd)
    return path


def _param_set(conn, sysid: int, value: float, timeout_s: float = 3.0) -> tuple:
    """PARAM_SET over `conn`; (the PARAM_ERROR or None, the echoed value or None)."""
    conn.mav.param_set_send(sysid, 1, PARAM.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32)
    err = echo = None
    deadline = time.monotonic() + timeout_s
    while echo is None and time.monotonic() < deadline:
        msg = conn.recv_match(type=["PARAM_ERROR", "PARAM_VALUE"], blocking=True, timeout=0.5)
        if msg is None or msg.param_id != PARAM:
            continue
        if msg.get_type() == "PARAM_ERROR":
            err = msg
        else:
            echo = to_float32(msg.param_value)
    return err, echo


def _limit(pids, nbytes: int) -> None:
    """The soft file-size limit of running processes (the hard one stays: raising it back needs a privilege)."""
    inf = resource.RLIM_INFINITY
    for pid in pids:
        hard = resource.prlimit(pid, resource.RLIMIT_FSIZE)[1]
        soft = hard if nbytes == inf else (nbytes if hard == inf else min(nbytes, hard))
        resource.prlimit(pid, resource.RLIMIT_FSIZE, (soft, hard))


def _gcs_download(v, path: str, key: bytes, d: str, limit_bytes: int | None = None):
    url = f"udpout:127.0.0.1:{v.running.link_port(v._link_name)}"
    env = dict(os.environ, GCS_SIGNING_KEY_FILE=os.path.join(d, "none.key"))
    preexec = (lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, resource.RLIM_INFINITY))) \
        if limit_bytes else None
    return subprocess.run([sys.executable, "-m", "fcuemu.groundstation", "--connect", url, "--sysid", str(v.sysid),
                           "--no-tlog", "--signing-key", key.hex(), "mission", "download", path],
                          capture_output=True, text=True, env=env, timeout=60, preexec_fn=preexec)


def run(log=None) -> dict:
    """One vehicle on the small disk (its parameter and signing files and its logs there), and gcs."""
    from fcuemu.groundstation.files import planfile

    rows = {}
    with small_disk() as (d, mode):
        params = os.path.join(d, "vehicle.params.json")
        signing = os.path.join(d, "vehicle.params.signing.json")
        log_dir = os.path.join(d, "logs")
        mission = os.path.join(d, "mission.plan")
        v, conn = _trusted_vehicle(params, log_dir)
        try:
            v.set_param(PARAM, 2.5)
            v.upload_mission([(k, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_NAV_WAYPOINT, 0, 0, 0,
                               float("nan"), 473977420 + 1000 * k, 85455940, 10.0) for k in range(3)])
            key0 = bytes(range(32))
            rows["key set with room"] = {"ok": _setup_signing(conn, v.sysid, key0) is not None}
            conn.setup_signing(key0, sign_outgoing=True, allow_unsigned_callback=lambda mav, msg_id: True)
            first = _gcs_download(v, mission, key0, d)
            rows["gcs mission download with room"] = {"ok": first.returncode == 0, "exit": first.returncode}
            before = open(params, "rb").read()
            key_before = open(signing, "rb").read()
            mission_before = open(mission, "rb").read() if os.path.exists(mission) else b""
            fcu = v.group.children["fcu"]
            if mode.startswith("tmpfs"):
                filler = fill(d)
            else:
                filler = None
                _limit([fcu.pid, v.group.children["sim"].pid], 1)
            # Parameters: refused, the file as it was, the vehicle flying on.
            err, echo = _param_set(conn, v.sysid, 3.5)
            kept = read_param_file(params, all_definitions()).get(PARAM)
            unchanged = open(params, "rb").read() == before
            rows["parameter set, disk full"] = {
                "ok": err is not None and echo == to_float32(2.5) and unchanged and kept == to_float32(2.5),
                "refused": err is not None, "echo": echo, "file_unchanged": unchanged}
            # Keys: refused, the key file as it was.
            text = _setup_signing(conn, v.sysid, bytes(range(1, 33))) or ""
            rows["signing key set, disk full"] = {"ok": "refused" in text and open(signing, "rb").read() == key_before,
                                                  "answer": text}
            # A ground station's mission file: exit 5, the old file whole, no temporary file left.
            second = _gcs_download(v, mission, key0, d, None if filler else 64)
            strays = [f for f in os.listdir(d) if f.startswith(".mission.plan.")]
            rows["gcs mission download, disk full"] = {
                "ok": second.returncode == 5 and open(mission, "rb").read() == mission_before and not strays
                and len(planfile.load(mission).items) == 3 and "Traceback" not in second.stderr,
                "exit": second.returncode, "message": second.stderr.strip()[-160:]}
            # Logs: stopped with a message; the vehicle flies on and answers.
            time.sleep(1.0)
            conn.mav.param_request_read_send(v.sysid, 1, PARAM.encode(), -1)
            answer = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=5.0)
            rows["vehicle flies on and answers"] = {"ok": v.group.poll_failure() is None and answer is not None}
            # Room again: a parameter set works.
            if filler:
                os.unlink(filler)
            else:
                _limit([fcu.pid, v.group.children["sim"].pid], resource.RLIM_INFINITY)
            err, echo = _param_set(conn, v.sysid, 4.5)
            on_disk = read_param_file(params, all_definitions()).get(PARAM)
            rows["parameter set, room again"] = {
                "ok": err is None and echo == to_float32(4.5) and on_disk == to_float32(4.5),
                "error": err and err.error, "echo": echo, "on_disk": on_disk}
        finally:
            conn.close()
            v.stop()
        logs_ok, note = _logs_whole(log_dir)
        rows["logs read back"] = {"ok": logs_ok, "note": note}
    return {"mode": mode, "ok": all(r["ok"] for r in rows.values()), "rows": rows}
