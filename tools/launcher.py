"""Start, supervise and stop the sim and fcu processes (and a vserial bridge): one place for all.

Used by `fcuemu sitl`, `pil`, `campaign`, `bench` and the tests. Guarantees:
- every child runs in its own session (its own process group) and dies with us: the
  children arm PR_SET_PDEATHSIG from the FCUEMU_PARENT_PID we pass them, and `stop()`
  (called from `finally` / the context manager) sends SIGTERM, then SIGKILL after a grace
  period, to each group;
- ports are chosen by the process that owns the socket (bind to port 0 or first free
  instance) and reported back on the child's stdout as `@fcuemu {json}` lines; we never
  probe a port and close it;
- a child that exits unexpectedly is noticed at once, named in `failure`, and the
  others are stopped.
"""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field

EVENT_PREFIX = "@fcuemu "


class LaunchError(RuntimeError):
    pass


@dataclass
class Child:
    name: str
    proc: subprocess.Popen
    events: "queue.Queue[dict]" = field(default_factory=queue.Queue)
    ready: dict | None = None
    summary: dict | None = None
    lines: list = field(default_factory=list)

    @property
    def pid(self) -> int:
        return self.proc.pid


def child_env() -> dict:
    env = dict(os.environ)
    env["FCUEMU_PARENT_PID"] = str(os.getpid())
    env["PYTHONUNBUFFERED"] = "1"
    return env


class ProcessGroup:
    """A set of supervised children. Use as a context manager."""

    def __init__(self, stderr=None):
        self.children: dict[str, Child] = {}
        self.failure: str | None = None
        self._stderr = stderr
        self._lock = threading.Lock()
        self._exit_events: "queue.Queue[str]" = queue.Queue()
        self._cleanups: list = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        return False

    def spawn(self, name: str, argv: list[str], stdout_lines: bool = False) -> Child:
        proc = subprocess.Popen(
            argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=self._stderr,
            env=child_env(), start_new_session=True, text=True, bufsize=1)
        child = Child(name, proc)
        self.children[name] = child
        threading.Thread(target=self._reader, args=(child, stdout_lines), daemon=True,
                         name=f"fcuemu-{name}-reader").start()
        return child

    def _reader(self, child: Child, keep_lines: bool) -> None:
        for line in child.proc.stdout:
            if line.startswith(EVENT_PREFIX):
                try:
                    ev = json.loads(line[len(EVENT_PREFIX):])
                except json.JSONDecodeError:
                    continue
                if ev.get("event") == "ready":
                    child.ready = ev
                elif ev.get("event") == "summary":
                    child.summary = ev
                child.events.put(ev)
            else:
                if keep_lines:
                    child.lines.append(line)
                else:
                    sys.stdout.write(line)
        child.proc.wait()
        child.events.put({"event": "exit", "rc": child.proc.returncode})
        self._exit_events.put(child.name)

    def wait_ready(self, name: str, timeout_s: float = 20.0) -> dict:
        child = self.children[name]
        deadline = time.monotonic() + timeout_s
        while child.ready is None:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise LaunchError(f"{name} did not become ready within {timeout_s:.0f} s")
            try:
                ev = child.events.get(timeout=min(remaining, 0.5))
            except queue.Empty:
                continue
            if ev.get("event") == "exit":
                raise LaunchError(f"{name} exited with status {ev['rc']} before it was ready")
        return child.ready

    def poll_failure(self) -> str | None:
        """Name the first child that exited (with its status); None while all run."""
        if self.failure is None:
            for child in self.children.values():
                rc = child.proc.poll()
                if rc is not None:
                    self.failure = f"{child.name} exited with status {rc}"
                    break
        return self.failure

    def wait_any_exit(self, timeout_s: float | None) -> str | None:
        """Block until some child exits (returns its name) or the timeout passes (None)."""
        try:
            return self._exit_events.get(timeout=timeout_s)
        except queue.Empty:
            return None

    def stop(self, grace_s: float = 2.0) -> None:
        """SIGTERM every child's process group, SIGKILL what is left after `grace_s`."""
        alive = [c for c in self.children.values() if c.proc.poll() is None]
        for c in alive:
            _signal_group(c.proc, signal.SIGTERM)
        deadline = time.monotonic() + grace_s
        for c in alive:
            try:
                c.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                _signal_group(c.proc, signal.SIGKILL)
                c.proc.wait()
        # Reap group members that outlived their leader (none expected).
        for c in self.children.values():
            _signal_group(c.proc, signal.SIGKILL)
        while self._cleanups:
            self._cleanups.pop()()

    def on_stop(self, fn) -> None:
        """Run `fn` once the children are gone (e.g. remove their scratch directory)."""
        self._cleanups.append(fn)


def _signal_group(proc: subprocess.Popen, sig: int) -> None:
    try:
        os.killpg(proc.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass
