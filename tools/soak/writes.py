"""Writes interrupted by kill -9 and by a full disk: parameters, signing keys, missions, logs.

kill -9, over `cycles` cycles each:
  parameters  a client sets MPC_XY_VEL_MAX to a new value again and again; the fcu is killed at a
              random moment; its `--params` file must load and hold the last value it echoed (or
              the one in flight), and the next fcu must start on it;
  keys        SETUP_SIGNING with a new key again and again over a trusted link; the fcu is killed;
              the signing file must load and hold the last key it confirmed (or the one in flight);
  logs        the same kills: fcu_steps.bin and sim_states.bin read back (whole rows, time rising),
              fcu.tlog parses frame by frame;
  missions    `gcs mission download FILE` killed at a random moment: FILE is absent or whole.
A full disk (a small tmpfs when this user may mount one, else RLIMIT_FSIZE on the process):
  parameters and keys are refused, saying so, the files on disk stay as they were and the vehicle
  flies on; the logs stop with a message and read back; `gcs mission download` exits 5, the old
  file whole; with room again, a parameter set works.
"""

from __future__ import annotations

import contextlib
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from fcuemu.fcu.params.registry import all_definitions, read_param_file, to_float32  # noqa: E402
from fcuemu.iolib.signing import fingerprint  # noqa: E402
from fcuemu.iolib.steplog import read as read_steplog  # noqa: E402

from ..vehicle import SimVehicle, VehicleError  # noqa: E402

PARAM = "MPC_XY_VEL_MAX"


def _fcu_pid(v: SimVehicle) -> int:
    return v.group.children["fcu"].pid


def _kill_later(pid: int, after_s: float) -> threading.Thread:
    def kill():
        time.sleep(after_s)
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    t = threading.Thread(target=kill, daemon=True)
    t.start()
    return t


def _logs_whole(log_dir: str) -> tuple[bool, str]:
    """Step logs of whole rows with rising time, a tlog whose every frame parses (a torn tail aside)."""
    for name in ("fcu_steps.bin", "sim_states.bin"):
        try:
            log = read_steplog(os.path.join(log_dir, name))
        except (OSError, ValueError) as e:
            return False, f"{name}: {e}"
        t = log["t_us"]
        if len(t) and not (t[1:] > t[:-1]).all():
            return False, f"{name}: time does not rise"
    path = os.path.join(log_dir, "fcu.tlog")
    mlog = mavutil.mavlink_connection(path, dialect="common")
    frames = bad = 0
    while True:
        msg = mlog.recv_msg()
        if msg is None:
            break
        if msg.get_type() == "BAD_DATA":
            bad += 1
        else:
            frames += 1
    if bad > 1:  # the last frame may be torn by the kill
        return False, f"fcu.tlog: {bad} bad stretches in {frames} frames"
    return True, f"{frames} tlog frames"


def params_kill(rng: random.Random, cycles: int, log=None) -> dict:
    d = tempfile.mkdtemp(prefix="fcuemu-soak-params-")
    path = os.path.join(d, "vehicle.params.json")
    rows = []
    try:
        for i in range(cycles):
            log_dir = os.path.join(d, f"logs{i}")
            v = SimVehicle(params_file=path, log_dir=log_dir, start_paused=False, speed=1.0, peer_timeout_s=5.0,
                           seed=i)
            v.start()
            echoed, in_flight, sets = None, None, 0
            _kill_later(_fcu_pid(v), rng.uniform(0.2, 1.5))
            try:
                while True:
                    in_flight = to_float32(1.0 + (i * 1000 + sets) * 0.001)
                    msg = v.set_param(PARAM, in_flight, timeout_s=2.0)
                    if msg is None or to_float32(msg.param_value) != in_flight:
                        break
                    echoed, sets = in_flight, sets + 1
            except VehicleError:
                pass
            v.stop()
            try:
                on_disk = read_param_file(path, all_definitions()).get(PARAM)
                whole = True
            except ValueError as e:
                on_disk, whole = str(e), False
            logs_ok, logs_note = _logs_whole(log_dir)
            ok = whole and (on_disk in (echoed, in_flight) or (echoed is None and on_disk is None)) and logs_ok
            rows.append({"cycle": i, "sets_echoed": sets, "last_echoed": echoed, "on_disk": on_disk, "ok": ok,
                         "logs": logs_note})
            if log:
                log(f"  params kill {i}: {sets} sets echoed, file holds {on_disk} ({'ok' if ok else 'PROBLEM'})")
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return {"cycles": len(rows), "ok": all(r["ok"] for r in rows), "sets": sum(r["sets_echoed"] for r in rows),
            "rows": rows}


def _trusted_vehicle(params: str, log_dir: str | None = None, seed: int = 0) -> tuple:
    v = SimVehicle(params_file=params, log_dir=log_dir, start_paused=False, speed=1.0, peer_timeout_s=5.0, seed=seed,
                   mavlink=["udpin:127.0.0.1:0;trusted"])
    v.start()
    conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{v.running.link_port('extra0')}", source_system=255,
                                      source_component=190, dialect="common")
    conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    conn.wait_heartbeat(timeout=10)
    return v, conn


def _setup_signing(conn, sysid: int, key: bytes, timeout_s: float = 3.0) -> str | None:
    """SETUP_SIGNING; the vehicle's answer (STATUSTEXT), or None."""
    from fcuemu.iolib.signing import timestamp_now

    conn.mav.setup_signing_send(sysid, 1, list(key), timestamp_now())
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = conn.recv_match(type="STATUSTEXT", blocking=True, timeout=0.5)
        if msg is not None and ("signing" in msg.text.lower()):
            return msg.text
    return None


def keys_kill(rng: random.Random, cycles: int, log=None) -> dict:
    from fcuemu.fcu.mavlink.signing import VehicleSigning

    d = tempfile.mkdtemp(prefix="fcuemu-soak-keys-")
    params = os.path.join(d, "vehicle.params.json")
    signing = os.path.join(d, "vehicle.params.signing.json")
    rows = []
    try:
        for i in range(cycles):
            v, conn = _trusted_vehicle(params, seed=i)
            confirmed, in_flight, n = None, None, 0
            _kill_later(_fcu_pid(v), rng.uniform(0.3, 2.0))
            while True:
                in_flight = bytes(rng.randrange(256) for _ in range(32))
                text = _setup_signing(conn, v.sysid, in_flight)
                if text is None or fingerprint(in_flight) not in text:
                    break
                confirmed, n = in_flight, n + 1
            conn.close()
            v.stop()
            try:
                key = VehicleSigning(signing).key
                whole = True
            except ValueError as e:
                key, whole = str(e), False
            ok = whole and key in (confirmed, in_flight) and (confirmed is not None or n == 0)
            rows.append({"cycle": i, "keys_confirmed": n, "ok": ok,
                         "on_disk": fingerprint(key) if isinstance(key, bytes) else key})
            if log:
                log(f"  keys kill {i}: {n} keys confirmed, file holds {rows[-1]['on_disk']} "
                    f"({'ok' if ok else 'PROBLEM'})")
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return {"cycles": len(rows), "ok": all(r["ok"] for r in rows), "keys": sum(r["keys_confirmed"] for r in rows),
            "rows": rows}


def _gcs(args, env=None, preexec=None):
    return subprocess.Popen([sys.executable, "-m", "fcuemu.groundstation", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, preexec_fn=preexec, start_new_session=True)


def missions_kill(rng: random.Random, cycles: int, log=None) -> dict:
    from fcuemu.groundstation.files import planfile

    d = tempfile.mkdtemp(prefix="fcuemu-soak-missions-")
    env = dict(os.environ, GCS_LOG_DIR=d, GCS_SIGNING_KEY_FILE=os.path.join(d, "none.key"))
    rows = []
    v = SimVehicle(start_paused=False, speed=1.0, peer_timeout_s=5.0)
    v.start()
    try:
        items = [(k, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, float("nan"),
                  473977420 + 1000 * k, 85455940, 10.0) for k in range(60)]
        v.upload_mission(items)
        url = f"udpout:127.0.0.1:{v.running.link_port(v._link_name)}"
        for i in range(cycles):
            path = os.path.join(d, f"m{i}.plan")
            p = _gcs(["--connect", url, "--sysid", str(v.sysid), "--no-tlog", "mission", "download", path], env)
            time.sleep(rng.uniform(0.3, 2.5))
            p.kill()
            p.communicate()
            if not os.path.exists(path):
                ok, note = True, "absent"
            else:
                try:
                    n = len(planfile.load(path).items)
                    ok, note = n == len(items), f"whole ({n} items)"
                except planfile.PlanError as e:
                    ok, note = False, str(e)
            # A writer killed between its temporary file and the rename leaves that file (a name starting
            # with '.'), never a torn FILE: counted, not a failure.
            strays = len([f for f in os.listdir(d) if f.startswith(f".m{i}.plan.")])
            rows.append({"cycle": i, "file": note, "ok": ok, "stray_temp_files": strays})
            if log:
                log(f"  mission download kill {i}: {note} ({'ok' if ok else 'PROBLEM'})")
    finally:
        v.stop()
        shutil.rmtree(d, ignore_errors=True)
    return {"cycles": len(rows), "ok": all(r["ok"] for r in rows),
            "whole": sum(r["file"].startswith("whole") for r in rows),
            "stray_temp_files": sum(r["stray_temp_files"] for r in rows), "rows": rows}
