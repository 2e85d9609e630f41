"""One run attempt in its own process, supervised: start, timeout, kill, collect. Used by every engine.

A run's process is forked by a zygote (tools.campaign.zygote) that has already imported the
firmware, the plant and the scenario code, so a run pays for no imports, yet every run
starts from the same fresh state. The run process starts the sim and fcu processes itself
(tools.launcher: each in its own session, with PR_SET_PDEATHSIG).

Nothing is left behind: on timeout or cancel the run's session gets SIGTERM, then SIGKILL
after a grace period; and whatever the outcome, `collect()` sweeps every process whose
environment names the run as its launcher (FCUEMU_PARENT_PID, which the launcher sets) and
removes the run's scratch directory. If the engine dies, the zygote dies with it
(PR_SET_PDEATHSIG, EOF on its stdin), the runs with the zygote, and the sim and fcu
processes with their run.
"""

from __future__ import annotations

import json
import os
import queue
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

from ..launcher import child_env
from . import runproc

KILL_GRACE_S = 1.0


class ZygoteError(RuntimeError):
    pass


class Zygote:
    """The engine's end of one fork server. Thread-safe; `wakeup_fd` turns readable on every exit."""

    def __init__(self, ready_timeout_s: float = 60.0):
        self.proc = subprocess.Popen([sys.executable, "-m", "fcuemu.tools.campaign.zygote"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=None, env=child_env(), start_new_session=True)
        self._lock = threading.Lock()
        self._cond = threading.Condition(self._lock)
        self._started: dict = {}
        self._exits: dict = {}
        self._ready: "queue.Queue" = queue.Queue()
        self._next = 0
        self._r, self._w = os.pipe()
        os.set_blocking(self._r, False)
        self.dead = False
        threading.Thread(target=self._reader, daemon=True, name="fcuemu-zygote-reader").start()
        try:
            ev = self._ready.get(timeout=ready_timeout_s)
        except queue.Empty:
            self.close()
            raise ZygoteError(f"the run server did not start within {ready_timeout_s:g} s") from None
        if ev is None:
            raise ZygoteError(f"the run server exited with status {self.proc.wait()} while starting")
        self.pid = ev["pid"]

    @property
    def wakeup_fd(self) -> int:
        return self._r

    def _reader(self) -> None:
        started = self._cond
        for line in self.proc.stdout:
            try:
                ev = json.loads(line)
            except ValueError:
                continue
            kind = ev.get("event")
            if kind == "ready":
                self._ready.put(ev)
            elif kind == "started":
                with self._lock:
                    self._started[ev["key"]] = ev["pid"]
                    started.notify_all()
            elif kind == "exit":
                with self._lock:
                    self._exits[ev["key"]] = ev["code"]
                os.write(self._w, b"x")
        self.dead = True
        self._ready.put(None)
        with self._lock:
            started.notify_all()
        os.write(self._w, b"x")

    def spawn(self, spec: dict, scratch: str, engine_pid: int, timeout_s: float = 10.0) -> tuple[int, int]:
        """Fork a run process; returns (key, pid)."""
        with self._lock:
            key = self._next
            self._next += 1
        req = json.dumps({"op": "run", "key": key, "spec": spec, "scratch": scratch, "engine_pid": engine_pid})
        try:
            self.proc.stdin.write(req.encode() + b"\n")
            self.proc.stdin.flush()
        except (BrokenPipeError, ValueError) as e:
            raise ZygoteError(f"the run server is gone: {e}") from None
        deadline = time.monotonic() + timeout_s
        with self._lock:
            while key not in self._started:
                if self.dead or time.monotonic() >= deadline:
                    raise ZygoteError("the run server did not fork the run")
                self._cond.wait(timeout=0.1)
            return key, self._started[key]

    def exitcode(self, key: int):
        with self._lock:
            code = self._exits.get(key)
        if code is None and self.dead:
            return -signal.SIGKILL  # the zygote died and took its runs with it
        return code

    def drain_wakeups(self) -> None:
        try:
            while os.read(self._r, 4096):
                pass
        except BlockingIOError:
            pass

    def close(self) -> None:
        try:
            self.proc.stdin.close()
        except (BrokenPipeError, OSError):
            pass
        try:
            self.proc.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


_ZYGOTE = None
_ZYGOTE_LOCK = threading.Lock()
SCRATCH_PREFIX = "fcuemu-run-"
OWNERS = "owners.json"


def zygote() -> Zygote:
    """This process's fork server (started on first use, restarted if it died).

    PR_SET_PDEATHSIG ties the server's life to the *thread* that started it: start it from a thread
    that lives as long as the runs (the engines use their main thread; a Ray task runs on its worker's)."""
    global _ZYGOTE
    with _ZYGOTE_LOCK:
        if _ZYGOTE is None or _ZYGOTE.dead:
            sweep_stale_scratch()
            _ZYGOTE = Zygote()
        return _ZYGOTE


def _identity(pid: int):
    """(pid, start time in clock ticks since boot): names a process, not just a reusable number.
    None for a process that is gone, a zombie (dead, not yet reaped) included."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        if fields[0] in ("Z", "X"):
            return None
        return [pid, int(fields[19])]
    except (OSError, IndexError, ValueError):
        return None


def _write_owners(scratch: str, owners: dict) -> None:
    tmp = os.path.join(scratch, OWNERS + ".tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(owners, f)
    os.replace(tmp, os.path.join(scratch, OWNERS))


def sweep_stale_scratch(root: str | None = None, orphan_age_s: float = 600.0) -> list:
    """Remove run scratch directories whose engine, run server and run process are all gone.

    The engine removes each run's directory when it collects it, and a run server removes its
    runs' when its engine dies; this catches the rest (an engine and its server both SIGKILLed,
    e.g. by Ray's raylet after a worker died). Directories of live campaigns, anyone's, stay."""
    root = root or tempfile.gettempdir()
    removed = []
    try:
        names = [n for n in os.listdir(root) if n.startswith(SCRATCH_PREFIX)]
    except OSError:
        return removed
    for name in names:
        path = os.path.join(root, name)
        try:
            with open(os.path.join(path, OWNERS), encoding="utf-8") as f:
                owners = json.load(f)
            stale = not any(ident and _identity(ident[0]) == ident for ident in owners.values())
        except FileNotFoundError:  # being set up right now, or its engine died in those microseconds
            try:
                stale = time.time() - os.stat(path).st_mtime > orphan_age_s
            except OSError:
                continue
        except (OSError, ValueError):
            continue
        if stale:
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed


def scratch_of(run_ids, root: str | None = None) -> list:
    """The scratch directories (under `root`, default the temp dir) of these runs that still exist."""
    root = root or tempfile.gettempdir()
    prefixes = tuple(f"{SCRATCH_PREFIX}{r}-" for r in run_ids)
    try:
        return [n for n in os.listdir(root) if prefixes and n.startswith(prefixes)]
    except OSError:
        return []


def shutdown() -> None:
    global _ZYGOTE
    with _ZYGOTE_LOCK:
        if _ZYGOTE is not None:
            _ZYGOTE.close()
            _ZYGOTE = None


class RunHandle:
    """One attempt of one run. `start()`, then `poll()` until True, then `collect()`."""

    def __init__(self, spec: dict, timeout_s: float | None = None, scratch_root: str | None = None):
        self.spec = spec
        self.timeout_s = float(timeout_s if timeout_s is not None else spec.get("timeout_s", 300.0))
        self.scratch_root = scratch_root
        self.scratch = None
        self.pid = None
        self.t_start = None
        self.t_end = None
        self.reason = None  # "timeout" | "cancelled" when we stopped it
        self._kill_at = None
        self._z = None
        self._key = None

    def start(self) -> "RunHandle":
        self._z = zygote()
        self.scratch = tempfile.mkdtemp(prefix=f"{SCRATCH_PREFIX}{self.spec['run_id']}-", dir=self.scratch_root)
        owners = {"engine": _identity(os.getpid()), "zygote": _identity(self._z.pid)}
        _write_owners(self.scratch, owners)
        self.t_start = time.monotonic()
        try:
            self._key, self.pid = self._z.spawn(self.spec, self.scratch, os.getpid())
            _write_owners(self.scratch, {**owners, "run": _identity(self.pid)})
        except BaseException:
            shutil.rmtree(self.scratch, ignore_errors=True)
            raise
        return self

    @property
    def zygote(self) -> Zygote:
        return self._z

    @property
    def wakeup_fd(self) -> int:
        return self._z.wakeup_fd

    @property
    def exitcode(self):
        return self._z.exitcode(self._key)

    @property
    def deadline(self) -> float:
        return self._kill_at if self._kill_at is not None else self.t_start + self.timeout_s

    def poll(self) -> bool:
        """True once the process has exited. Enforces the wall timeout (SIGTERM, then SIGKILL)."""
        if self.exitcode is not None:
            if self.t_end is None:
                self.t_end = time.monotonic()
            return True
        now = time.monotonic()
        if self._kill_at is not None:
            if now >= self._kill_at:
                self.hard_kill()
        elif now >= self.t_start + self.timeout_s:
            self.terminate("timeout")
        return False

    def terminate(self, reason: str) -> None:
        """Ask the run to stop (SIGTERM to its session); `poll()` SIGKILLs it after the grace period."""
        if self.pid is None or self.exitcode is not None:
            return
        self.reason = self.reason or reason
        _signal_session(self.pid, signal.SIGTERM)
        self._kill_at = time.monotonic() + KILL_GRACE_S

    def hard_kill(self) -> None:
        if self.pid is not None and self.exitcode is None:
            _signal_session(self.pid, signal.SIGKILL)
        if self.pid is not None:
            self._sweep()
        self._kill_at = None

    def _sweep(self) -> None:
        """SIGKILL what the run left: the children it started (their environment names it) and
        those it forked (they stay in its session, tools/forked.py)."""
        sweep(self.pid, signal.SIGKILL)
        kill_session(self.pid, signal.SIGKILL)

    def wait(self, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while self.exitcode is None:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return False
            select.select([self.wakeup_fd], [], [], min(remaining, 0.05))
        return True

    def collect(self) -> tuple[dict, bytes | None]:
        """The attempt's result (an "error" one if the run left none) and its per-step file's bytes.

        Kills anything the run left behind, removes the scratch directory."""
        try:
            if not self.wait(5.0):
                self.hard_kill()
                self.wait(5.0)
            self.t_end = self.t_end or time.monotonic()
            self._sweep()
            result = self._read_result()
            if result.get("status") == "error" and not result.get("log_tail"):
                result["log_tail"] = _tail(os.path.join(self.scratch, "run.log"))
            steps = None
            if result.get("status") in ("pass", "fail"):
                path = os.path.join(self.scratch, runproc.STEPS)
                if os.path.exists(path):
                    with open(path, "rb") as f:
                        steps = f.read()
            result.setdefault("timing", {})["process_s"] = self.t_end - self.t_start
            return result, steps
        finally:
            shutil.rmtree(self.scratch, ignore_errors=True)
            sweep_stale_scratch(self.scratch_root)

    def _read_result(self) -> dict:
        path = os.path.join(self.scratch, runproc.RESULT)
        code = self.exitcode
        if self.reason is None and code == 0 and os.path.exists(path):
            with open(path, encoding="utf-8") as f:
                return json.load(f)
        if self.reason == "timeout":
            why = f"timeout: still running after {self.timeout_s:g} s wall"
        elif self.reason == "cancelled":
            why = "cancelled"
        elif code is not None and code < 0:
            why = f"run process killed by {signal.Signals(-code).name}"
        else:
            why = f"run process exited with status {code} and no result"
        return {"run_id": self.spec["run_id"], "index": self.spec["index"], "campaign": self.spec.get("campaign", ""),
                "mode": self.spec["mode"], "varied": self.spec["varied"], "status": "error", "error": why,
                "cancelled": self.reason == "cancelled", "assertions": [], "metrics": {}, "refused_commands": [],
                "log_tail": _tail(os.path.join(self.scratch, "run.log")), "timing": {}}


def run_one(spec: dict, timeout_s: float | None = None, scratch_root: str | None = None) -> tuple[dict, bytes | None]:
    """A whole attempt, blocking (the Ray engine's task body). An interrupt stops the run and re-raises."""
    h = RunHandle(spec, timeout_s, scratch_root).start()
    try:
        while not h.poll():
            select.select([h.wakeup_fd], [], [], 0.1)
    except BaseException:
        h.terminate("cancelled")
        h.wait(KILL_GRACE_S)
        h.hard_kill()
        h.collect()
        raise
    return h.collect()


def _signal_session(pid: int, sig: int) -> None:
    """Signal the run's session (its process group); before it made one, the process alone."""
    try:
        if os.getpgid(pid) == pid:
            os.killpg(pid, sig)
        else:
            os.kill(pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def sweep(launcher_pid: int, sig: int = signal.SIGKILL) -> list[int]:
    """Signal (the session of) every process whose environment names `launcher_pid` as its launcher."""
    needle = f"FCUEMU_PARENT_PID={launcher_pid}".encode()
    hit = []
    for name in os.listdir("/proc") if os.path.isdir("/proc") else ():
        if not name.isdigit() or int(name) == os.getpid():
            continue
        try:
            with open(f"/proc/{name}/environ", "rb") as f:
                env = f.read().split(b"\0")
        except OSError:
            continue
        if needle in env:
            pid = int(name)
            hit.append(pid)
            _signal_session(pid, sig)
    return hit


def kill_session(sid: int, sig: int = signal.SIGKILL) -> list[int]:
    """Signal every process of session `sid`, whatever process group it made for itself (Ray gives each
    worker its own); the caller's own process last, if it is a member."""
    members = []
    for name in os.listdir("/proc") if os.path.isdir("/proc") else ():
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid:  # state ppid pgrp session ...
            members.append(int(name))
    me = os.getpid()
    for pid in sorted(members, key=lambda p: p == me):
        try:
            os.kill(pid, sig)
        except (ProcessLookupError, PermissionError):
            pass
    return members


def _tail(path: str, n: int = 20) -> str:
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return "".join(f.readlines()[-n:])
    except OSError:
        return ""
