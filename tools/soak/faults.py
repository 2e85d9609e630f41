"""Processes killed and frozen at random times: the peer notices, nothing hangs, nothing prints a traceback.

A cycle starts a real `fcuemu sitl` (the launcher, its sim and fcu, and with `--link serial` its
vserial pair), waits a random while after it is ready, then does one thing to one process:
  kill     SIGKILL;
  stop     SIGSTOP for a random while (a short one, which the vehicle must ride out, or one longer
           than the peer timeout, which must end the run), then SIGCONT.
Then it waits for the outcome with a wall-clock bound and checks: a killed or long-frozen child
ends the run with status 3 naming it (its peer noticed); a killed launcher takes its children with
it; a short freeze changes nothing (the run goes on, then stops cleanly on SIGTERM); every process
is gone at the end; no traceback on any stderr. The time from the fault to the end is recorded.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time

PEER_TIMEOUT_S = 1.0  # the default: a loaded machine must not read as a dead peer
GONE_BOUND_S = 10.0  # nothing may take longer than this to end after the fault (or the stop)


def _children(pid: int) -> dict:
    """name -> pid of the launcher's children (tools.child sim / fcu / vserial)."""
    out = {}
    ps = subprocess.run(["ps", "-o", "pid=,args=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    for line in ps.splitlines():
        parts = line.split()
        if len(parts) > 4 and parts[3] == "fcuemu.tools.child":
            out.setdefault(parts[4], int(parts[0]))
    return out


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


class _Watch:
    """When every one of `pids` is gone (a thread looks every 10 ms from the moment it starts)."""

    def __init__(self, pids):
        import threading

        self.pids, self.t0, self.gone_at = list(pids), time.monotonic(), None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not self._stop.is_set():
            if not any(_alive(p) for p in self.pids):
                self.gone_at = time.monotonic()
                return
            time.sleep(0.01)

    def wait(self, bound_s: float) -> float | None:
        """Seconds from the start until all were gone, or None if they were not within `bound_s` more."""
        self._thread.join(bound_s)
        self._stop.set()
        return None if self.gone_at is None else self.gone_at - self.t0


def cycle(rng: random.Random, victim: str, fault: str, link: str = "udp", log=None) -> dict:
    """One start, one fault, the outcome."""
    args = [sys.executable, "-m", "fcuemu.tools.cli", "sitl", "--instance", "auto", "--speed", "1",
            "--peer-timeout", repr(PEER_TIMEOUT_S), "--link", link]
    err_path = os.path.join(os.environ.get("TMPDIR", "/tmp"), f"fcuemu-soak-fault-{os.getpid()}-{rng.random()}.err")
    err = open(err_path, "w+")
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=err, text=True, start_new_session=True)
    row = {"victim": victim, "fault": fault, "link": link, "ok": False}
    pids = []
    try:
        line = p.stdout.readline()
        if "ready" not in line:
            row["problem"] = f"no ready line: {line!r}"
            return row
        kids = _children(p.pid)
        pids = [p.pid] + list(kids.values())
        target = p.pid if victim == "launcher" else kids.get(victim)
        if target is None:
            row["problem"] = f"no {victim} process (children: {kids})"
            return row
        time.sleep(rng.uniform(0.05, 1.5))
        watch = _Watch(pids)
        stop_s = 0.0
        if fault == "kill":
            os.kill(target, signal.SIGKILL)
        else:
            stop_s = rng.choice((rng.uniform(0.05, 0.5 * PEER_TIMEOUT_S), rng.uniform(3 * PEER_TIMEOUT_S, 6.0)))
            os.kill(target, signal.SIGSTOP)
            time.sleep(stop_s)
            try:
                os.kill(target, signal.SIGCONT)
            except ProcessLookupError:  # its peer noticed, and the launcher ended it meanwhile
                pass
        row["stop_s"] = round(stop_s, 3)
        survives = fault == "stop" and (stop_s < 0.5 * PEER_TIMEOUT_S + 0.01 or victim == "launcher")
        if survives:  # ridden out: it runs on, then ends cleanly on SIGTERM
            time.sleep(1.0)
            row["survived"] = p.poll() is None and all(_alive(q) for q in pids)
            watch = _Watch(pids)
            os.kill(p.pid, signal.SIGTERM)
        try:
            rc = p.wait(GONE_BOUND_S)
        except subprocess.TimeoutExpired:
            rc = None
        row["status"] = rc if victim != "launcher" or fault != "kill" else "killed"
        gone = watch.wait(GONE_BOUND_S)
        row["ended_s"] = round(gone, 3) if gone is not None else None
        err.seek(0)
        text = err.read()
        row["traceback"] = "Traceback" in text
        if victim == "launcher" and fault == "kill":
            expected = True
        elif survives:
            expected = row["survived"] and rc == 0
        else:  # the victim, or (frozen) its peer that noticed, is named; the run ends with status 3
            expected = rc == 3 and "exited unexpectedly" in text
        row["ok"] = bool(expected and gone is not None and not row["traceback"])
        if not row["ok"]:
            row["problem"] = text[-600:]
        return row
    finally:
        for q in pids:
            try:
                os.kill(q, signal.SIGCONT)
                os.kill(q, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if p.poll() is None:
            p.kill()
        p.wait()
        err.close()
        os.unlink(err_path)
        if log:
            log(f"  fault {victim} {fault}: {'ok' if row['ok'] else 'PROBLEM ' + row.get('problem', '')[:200]}")


ALL_PAIRS = tuple((v, f) for v in ("launcher", "sim", "fcu", "vserial") for f in ("kill", "stop"))


def run(seed: int, cycles: int, pairs=ALL_PAIRS, log=None) -> dict:
    """`cycles` cycles of each (victim, fault); vserial on a serial-link vehicle. Figures per pair."""
    rng = random.Random(seed)
    rows = []
    for _ in range(cycles):
        for victim, fault in pairs:
            rows.append(cycle(rng, victim, fault, "serial" if victim == "vserial" else "udp", log))
    table = {}
    for victim, fault in pairs:
        rs = [r for r in rows if r["victim"] == victim and r["fault"] == fault]
        ends = [r["ended_s"] for r in rs if r.get("ended_s") is not None]
        table[f"{victim} {fault}"] = {"cycles": len(rs), "ok": sum(r["ok"] for r in rs),
                                      "tracebacks": sum(r.get("traceback", False) for r in rs),
                                      "ridden_out": sum(bool(r.get("survived")) for r in rs),
                                      "max_end_s": max(ends) if ends else None}
    return {"pairs": table, "cycles": len(rows), "ok": all(r["ok"] for r in rows),
            "problems": [r for r in rows if not r["ok"]][:5]}
