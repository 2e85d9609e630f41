"""What runs inside one run's own process: fly the scenario (PIL or MIL), judge it, write the result.

`main(spec, scratch, engine_pid)` is the process target (forked by tools.campaign.execute from a
pre-imported server). It puts itself in its own session, dies with its server (PR_SET_PDEATHSIG)
and with the engine (a watchdog), sends its output and its children's to `scratch/run.log`,
and writes `scratch/steps.npz` then `scratch/result.json` (each by rename, so a file that is
there is whole). `fly(spec, scratch)` is the same thing without the process around it.
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import sys
import tempfile
import threading
import time
import traceback

import numpy as np

from fcuemu.iolib.files import atomic_write, atomic_write_with

from ..scenario import format as scenario_format
from ..scenario.assertions import evaluate, evaluate_all, signals
from ..scenario.drivers import MilDriver, PilDriver
from ..launcher import fork_programs
from ..scenario.runner import ScenarioRunner
from . import toml_out
from .spec import METRIC_KINDS

# Per-step signals kept in <run_id>.npz (plus any a metric or assertion names).
STEP_SIGNALS = ("t", "x", "y", "z", "vx", "vy", "vz", "alt", "roll", "pitch", "yaw", "p", "q", "r", "speed_xy",
                "est_x", "est_y", "est_z", "est_vx", "est_vy", "est_vz", "est_alt", "est_yaw",
                "sp_x", "sp_y", "sp_z", "sp_vx", "sp_vy", "sp_vz", "sp_yaw", "thrust",
                "u1", "u2", "u3", "u4", "armed", "on_ground", "ref_x", "ref_y", "ref_z", "ref_yaw", "ref_alt")
RESULT = "result.json"
FORKED = ("sim", "fcu")  # the children a run forks rather than starts (its server preloads them)
STEPS = "steps.npz"
PIDS = "children.json"


class Cancelled(BaseException):
    """SIGTERM / SIGINT / SIGHUP in a run process: unwind, stop the children, write nothing."""


def _on_signal(signum, frame):
    signal.signal(signum, signal.SIG_IGN)  # once: let the cleanup finish
    raise Cancelled(signal.Signals(signum).name)


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
        return False
    except ProcessLookupError:
        return True
    except PermissionError:
        return False


def _orphaned(server_pid: int, engine_pid: int) -> bool:
    return os.getppid() != server_pid or _gone(engine_pid)


def _die_with(server_pid: int, engine_pid: int) -> None:
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if _orphaned(server_pid, engine_pid):
        os._exit(1)

    def watchdog():
        while True:
            time.sleep(0.5)
            if _orphaned(server_pid, engine_pid):
                os.kill(os.getpid(), signal.SIGTERM)
                return

    threading.Thread(target=watchdog, daemon=True, name="fcuemu-run-watchdog").start()


def main(spec: dict, scratch: str, engine_pid: int) -> None:
    server_pid = os.getppid()
    os.setsid()
    fork_programs(*FORKED)  # our server imported them: no interpreter to start per child
    for s in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(s, _on_signal)
    _die_with(server_pid, engine_pid)
    log = os.open(os.path.join(scratch, "run.log"), os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    os.dup2(log, 1)
    os.dup2(log, 2)
    os.close(log)
    sys.stdout = open(1, "w", buffering=1, closefd=False)
    sys.stderr = open(2, "w", buffering=1, closefd=False)
    tempfile.tempdir = scratch  # the launcher's per-vehicle temporary files land here, removed with it
    os.environ["TMPDIR"] = scratch
    try:
        result, steps = fly(spec, scratch)
    except Cancelled:
        # Stopped; the sim and fcu are stopped too (fly's finally). Whoever stopped us collects the
        # scratch directory, unless nobody is left to (the server was killed, e.g. by Ray's raylet
        # with the worker it belonged to): then it is ours to remove.
        if _orphaned(server_pid, engine_pid):
            import shutil

            shutil.rmtree(scratch, ignore_errors=True)
        os._exit(3)
    if steps is not None:
        atomic_write_with(os.path.join(scratch, STEPS), lambda f: np.savez_compressed(f, **steps))
    atomic_write(os.path.join(scratch, RESULT), json.dumps(result, indent=1, allow_nan=True))
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def materialize(spec: dict, directory: str) -> dict:
    """The run's scenario document, with its airframe written to `directory` when it is not stock."""
    raw = json.loads(json.dumps(spec["scenario"]))
    if spec.get("airframe"):
        path = os.path.join(directory, f"{spec['airframe']['name']}.toml")
        with open(path, "w", encoding="utf-8") as f:
            f.write(toml_out.dumps(spec["airframe"]["toml"]))
        raw["airframe"] = path
    if spec.get("firmware_params"):
        raw["params"] = {**spec["firmware_params"], **raw.get("params", {})}
    return raw


def fly(spec: dict, scratch: str) -> tuple[dict, dict | None]:
    """One run: (result dict, per-step arrays or None). Errors become a result with status "error"."""
    t0 = time.monotonic()
    result = {"run_id": spec["run_id"], "index": spec["index"], "campaign": spec.get("campaign", ""),
              "mode": spec["mode"], "varied": spec["varied"], "status": "error", "error": None, "assertions": [],
              "metrics": {}, "refused_commands": [], "code": code_fingerprint(),
              "timing": {"host": socket.gethostname(), "pid": os.getpid()}}
    steps = None
    driver = None
    try:
        raw = materialize(spec, scratch)
        sc = scenario_format.parse(raw, spec.get("scenario_path", "<campaign run>"))
        result["seed"] = sc.seed
        t_start = time.monotonic()
        if spec["mode"] == "mil":
            driver = MilDriver(sc)
        else:
            driver = PilDriver(sc, speed=0.0, log_dir=os.path.join(scratch, "logs"))
            atomic_write(os.path.join(scratch, PIDS),
                         json.dumps({n: c.pid for n, c in driver.v.group.children.items()}))
        result["timing"]["start_s"] = time.monotonic() - t_start
        run = ScenarioRunner(sc, driver).run()
        if hasattr(driver, "stop"):
            driver.stop()
            result["lockstep"] = _lockstep(driver)
        result["timing"]["flight_s"] = time.monotonic() - t_start
        sig = signals(run)
        verdicts = evaluate_all(sc, run)
        result["assertions"] = [{"name": r.name, "passed": bool(r.passed), "message": r.message,
                                 "values": {k: float(v) for k, v in r.values.items()}} for r in verdicts]
        result["refused_commands"] = [{"t_s": t, "action": a, "result": int(res)}
                                      for t, a, res in run.command_results if res != 0]
        result["metrics"] = {m["name"]: metric(m, sig) for m in spec.get("metrics", [])}
        ok = all(r.passed for r in verdicts) and not result["refused_commands"]
        result["status"] = "pass" if ok else "fail"
        result["vehicle_s"] = float(sc.duration_s)
        keep = spec.get("steps", "all")
        if keep == "all" or (keep == "failed" and not ok):
            wanted = set(STEP_SIGNALS) | {m["signal"] for m in spec.get("metrics", [])} | \
                {a.signal for a in sc.assertions}
            steps = {k: np.asarray(v) for k, v in sig.items() if k in wanted}
    except Cancelled:
        raise
    except Exception as e:  # noqa: BLE001 - a run's failure is its result
        result["status"] = "error"
        result["error"] = f"{type(e).__name__}: {e}"
        result["traceback"] = traceback.format_exc(limit=8)
    finally:
        if driver is not None and hasattr(driver, "stop"):
            driver.stop()
    result["timing"]["run_s"] = time.monotonic() - t0
    return result, steps


def _lockstep(driver, wait_s: float = 0.5) -> dict:
    """The sim's lockstep counters (its summary line, read by the launcher after it exited): resends
    (a sensor sample sent again after no answer), stale_controls (an answer to an old sample),
    bad_frames. Non-zero means the run's two processes lost a step's exchange at least once."""
    deadline = time.monotonic() + wait_s
    while True:
        s = (driver.summaries() or {}).get("sim")
        if s or time.monotonic() >= deadline:
            break
        time.sleep(0.01)
    if not s:
        return {}
    return {k: int(s.get(k, 0)) for k in ("resends", "stale_controls", "bad_frames")}


def metric(m: dict, sig: dict) -> float | None:
    """One metric of a run: NaN when the signal or the window has nothing to measure."""
    check = METRIC_KINDS[m["kind"]]
    if check is not None:
        from ..scenario.format import Assertion

        a = Assertion(m["signal"], {check[0]: check[1]}, m.get("ref"), m["after_s"], m["before_s"], m["step_t"],
                      m["name"], m.get("settle_band_pct", 2.0))
        r = evaluate(a, sig)
        key = {"rmse_max": "rmse", "overshoot_pct_max": "overshoot_pct", "settle_s_max": "settle_s"}.get(check[0],
                                                                                                       check[0])
        return float(r.values[key]) if key in r.values else math.nan
    if m["signal"] not in sig:
        return math.nan
    t, s = sig["t"], sig[m["signal"]]
    w = (t >= m["after_s"]) & (t <= m["before_s"])
    if not w.any():
        return math.nan
    if m["kind"] == "mean":
        return float(np.nanmean(s[w]))
    if m["kind"] == "std":
        return float(np.nanstd(s[w]))
    ref = m.get("ref")
    if ref is None:
        ref_sig = sig.get("ref_" + m["signal"].removeprefix("est_"))
    elif isinstance(ref, str):
        ref_sig = sig.get(ref)
    else:
        ref_sig = np.full_like(s, float(ref))
    if ref_sig is None:
        return math.nan
    return float(np.nanmean(np.abs(s[w] - ref_sig[w])))


_FINGERPRINT = None


def code_fingerprint() -> str:
    """A digest of the code that decides a flight: fcu/, sim/, tools/*.py and tools/scenario/."""
    global _FINGERPRINT
    if _FINGERPRINT is None:
        import hashlib

        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        h = hashlib.sha256()
        files = []
        for sub in ("fcu", "sim", os.path.join("tools", "scenario")):
            for d, dirs, names in os.walk(os.path.join(root, sub)):
                dirs[:] = sorted(x for x in dirs if x != "__pycache__")
                files += [os.path.join(d, n) for n in names if n.endswith((".py", ".toml"))]
        tools = os.path.join(root, "tools")
        files += [os.path.join(tools, n) for n in os.listdir(tools) if n.endswith(".py")]
        for path in sorted(files):
            h.update(os.path.relpath(path, root).encode())
            with open(path, "rb") as f:
                h.update(f.read())
        _FINGERPRINT = h.hexdigest()[:12]
    return _FINGERPRINT
