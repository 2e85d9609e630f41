"""What users run, measured from outside: `fcuemu sitl --scenario ... --speed 0`, campaigns, process start,
and the machine's speed (a fixed pure-Python loop) to put beside every figure.

Each function returns plain numbers; `fcuemu bench` (cli.py) repeats them and writes BENCHMARKS.md.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time

from fcuemu.iolib.wire import API_BASE_PORT, GCS_PORT, HIL_BASE_PORT

from .lockstep import _Listener


def reference_loop_ms(n: int = 300_000) -> float:
    """A fixed pure-Python loop (float arithmetic, a list, a dict, calls): its best of 3, in ms.

    Numbers from two machines compare after dividing by their reference; on one machine it
    shows how loaded it was while a figure was taken."""
    def body(k: int) -> float:
        acc = 0.0
        d = {}
        xs = []
        for i in range(k):
            x = i * 0.5
            acc += x * x - acc * 1e-9
            if i & 15 == 0:
                d[i & 255] = acc
                xs.append(x)
        return acc + len(d) + len(xs)

    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        body(n)
        best = min(best, time.perf_counter() - t0)
    return best * 1e3


def _free(port: int) -> bool:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind(("127.0.0.1", port))
        return True
    except OSError:
        return False
    finally:
        s.close()


def _free_instance() -> int:
    for n in range(20, 200):
        if _free(API_BASE_PORT + n) and _free(HIL_BASE_PORT + n) and _free(18570 + n):
            return n
    raise RuntimeError("no free instance ports")


def sitl_rtf(seconds: float = 60.0, link: str = "udp") -> dict:
    """`fcuemu sitl --scenario hover --duration S --speed 0 --link LINK` as a user starts it: both links on
    (API 14540+N, GCS 14550) with a client listening on each, start-up and shut-down included.

    rtf = vehicle seconds / wall seconds from the launch to the command's exit."""
    n = _free_instance()
    api = _Listener(API_BASE_PORT + n)
    try:
        gcs = _Listener(GCS_PORT)
    except OSError:  # another vehicle's ground station has the port: measure without it, say so
        gcs = None
    argv = [sys.executable, "-m", "fcuemu.tools.cli", "sitl", "--scenario", "hover", "--duration", f"{seconds:g}",
            "--speed", "0", "--instance", str(n), "--link", link]
    try:
        t0 = time.perf_counter()
        r = subprocess.run(argv, capture_output=True, text=True, timeout=600, start_new_session=True)
        wall = time.perf_counter() - t0
    finally:
        api.close()
        if gcs is not None:
            gcs.close()
    if r.returncode != 0:
        raise RuntimeError(f"fcuemu sitl failed ({r.returncode}): {r.stdout[-500:]} {r.stderr[-1000:]}")
    m = re.search(r"in ([0-9.]+) s wall", r.stdout)
    return {"rtf": seconds / wall, "wall_s": wall, "inside_wall_s": float(m.group(1)) if m else float("nan"),
            "api_packets": api.packets, "gcs_packets": gcs.packets if gcs is not None else -1}


CAMPAIGN = """name = "bench-throughput"
description = "fcuemu bench: campaign throughput"
scenario = "{scenario}"
runs = {runs}
seed = 7

[vary]
seed = {{ sequence = 1000 }}
wind.speed_m_s = {{ uniform = [0.0, 2.0] }}
wind.from_deg = {{ uniform = [0.0, 360.0] }}

[[metric]]
name = "alt_max_err_m"
signal = "alt"
kind = "max_abs_error"
ref = 3.0
after_s = 4.5
"""


def campaign_runs_per_min(runs: int = 40, mil: bool = False, jobs: int = 2) -> dict:
    """`fcuemu campaign --jobs 2 [--mil]` over `runs` 7 s take-off-and-hover flights: runs per minute of wall,
    engine start-up and report included."""
    hover_short = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                               "tests", "tools", "campaign", "fixtures", "hover-short.toml")
    with tempfile.TemporaryDirectory(prefix="fcuemu-bench-campaign-") as tmp:
        scenario = hover_short if os.path.exists(hover_short) else "hover"  # an install without the tests
        spec = os.path.join(tmp, "campaign.toml")
        with open(spec, "w") as f:
            f.write(CAMPAIGN.format(scenario=scenario, runs=runs))
        argv = [sys.executable, "-m", "fcuemu.tools.cli", "campaign", spec, "--jobs", str(jobs), "--out",
                os.path.join(tmp, "out"), "--fresh", "--no-report"] + (["--mil"] if mil else [])
        t0 = time.perf_counter()
        r = subprocess.run(argv, capture_output=True, text=True, timeout=1800, start_new_session=True)
        wall = time.perf_counter() - t0
    if r.returncode not in (0, 1):  # 1: some run failed its assertion, still a measurement
        raise RuntimeError(f"fcuemu campaign failed ({r.returncode}): {r.stderr[-1000:]}")
    return {"runs_per_min": runs / wall * 60.0, "wall_s": wall}


def process_start_s(which: str = "fcu", instance: int = 38) -> dict:
    """Wall seconds from launching the fcu or the sim alone (default links, no state folder) to its ready line: the
    interpreter, the imports, the set-up, its sockets bound; no peer (it would wait for one)."""
    hil = f"udpout:127.0.0.1:{HIL_BASE_PORT + instance}" if which == "fcu" else "udp:127.0.0.1:0"
    argv = [sys.executable, "-m", f"fcuemu.{which}", "--instance", str(instance), "--hil", hil]
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        for line in proc.stdout:
            if line.startswith("@fcuemu ") and '"ready"' in line:
                return {"start_s": time.perf_counter() - t0}
        raise RuntimeError(f"{which} ended before its ready line: {proc.stderr.read()[-500:]}")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
