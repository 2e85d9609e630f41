"""Start, supervise and stop the sim and fcu processes (and a vserial bridge): one place for all.

Used by `fcuemu sitl`, `pil`, `campaign`, `bench` and the tests. Guarantees:
- every child runs in its own session (a forked one, `fork_programs`: its own process group
  in ours) and dies with us: the
  children arm PR_SET_PDEATHSIG from the FCUEMU_PARENT_PID we pass them, and `stop()`
  (called from `finally` / the context manager) sends SIGTERM, then SIGKILL after a grace
  period, to each group;
- ports are chosen by the process that owns the socket (bind to port 0 or first free
  instance) and reported back on the child's stdout as `@fcuemu {json}` lines; we never
  probe a port and close it;
- a child that exits unexpectedly is noticed at once, named in `failure`, and the
  others are stopped;
- `prestart(program, ...)` lets an interactive command (`fcuemu sitl`) start the interpreters
  and imports of its children while it is still parsing and checking its own arguments: a
  prestarted child imports its program, then waits on stdin for its arguments and does
  nothing a peer could see (no socket, no file, no output) until it has them. The next
  `spawn` of that program adopts it. One never adopted (the command failed its checks)
  reads end-of-file when the launcher exits and ends quietly;
- `fork_programs(program, ...)` lets a launcher that has those programs' modules imported (a
  campaign's run process) fork them instead of starting an interpreter (tools/forked.py).
"""

from __future__ import annotations

import atexit
import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time

EVENT_PREFIX = "@fcuemu "
CHILD_MODULE = "fcuemu.tools.child"  # `python -m CHILD_MODULE PROGRAM ARGS...` (tools/child.py)
EXIT_CHILD_DIED = 3  # a launcher's exit status when one of its children died under it
_prestarted: dict[str, subprocess.Popen] = {}
_forked: set[str] = set()  # programs this process forks (fork_programs)


class LaunchError(RuntimeError):
    pass


class Child:
    """A supervised child: its process, its `@fcuemu` events, its ready and summary lines (a plain
    class: `fcuemu sitl` imports this module before it prestarts the fcu, dataclasses cost ~14 ms)."""

    def __init__(self, name: str, proc: subprocess.Popen):
        self.name = name
        self.proc = proc
        self.events: "queue.Queue[dict]" = queue.Queue()
        self.ready: dict | None = None
        self.summary: dict | None = None
        self.lines: list = []
        self.exited = threading.Event()  # set by the reader once the process has been reaped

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
        self._exit_events: "queue.Queue[str]" = queue.Queue()
        self._exit_order: list[str] = []  # children's names as their readers reaped them
        self._cleanups: list = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        return False

    def spawn(self, name: str, argv: list[str], stdout_lines: bool = False) -> Child:
        proc = self._adopt(argv) if self._stderr is None else None
        if proc is None and self._stderr is None and argv[:3] == [sys.executable, "-m", CHILD_MODULE] \
                and len(argv) > 3 and argv[3] in _forked:
            from .forked import ForkedProcess

            proc = ForkedProcess(argv[3:])
        if proc is None:
            proc = subprocess.Popen(
                argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=self._stderr,
                env=child_env(), start_new_session=True, text=True, bufsize=1)
        child = Child(name, proc)
        self.children[name] = child
        threading.Thread(target=self._reader, args=(child, stdout_lines), daemon=True,
                         name=f"fcuemu-{name}-reader").start()
        return child

    @staticmethod
    def _adopt(argv: list[str]) -> subprocess.Popen | None:
        """The prestarted child for `argv`'s program, handed the rest of `argv`; None if there is none."""
        if argv[:3] != [sys.executable, "-m", CHILD_MODULE] or len(argv) < 4:
            return None
        proc = _prestarted.pop(argv[3], None)
        if proc is None:
            return None
        try:
            if proc.poll() is None:
                proc.stdin.write(json.dumps(argv[4:]) + "\n")
                proc.stdin.close()
                return proc
        except OSError:  # gone between the two (killed from outside)
            pass
        proc.wait()
        return None  # start one afresh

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
        self._exit_order.append(child.name)
        child.exited.set()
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
        """Name the first child that exited (with its status); None while all run.

        First in time, as the reader threads reaped them: a killed fcu takes its sim with it a
        moment later, and the report names the fcu."""
        if self.failure is None and self._exit_order:
            child = self.children[self._exit_order[0]]
            self.failure = f"{child.name} exited with status {child.proc.returncode}"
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
            # The reader thread reaps the child: its event wakes us at the exit (Popen.wait with a
            # timeout polls, up to 50 ms late per child).
            if not c.exited.wait(max(0.0, deadline - time.monotonic())) and c.proc.poll() is None:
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


def prestart(*programs: str) -> None:
    """Start `python -m fcuemu.tools.child PROGRAM -` for each program (see the module's doc)."""
    atexit.unregister(_discard_prestarted)  # once, however often we are called
    atexit.register(_discard_prestarted)
    for program in programs:
        if program not in _prestarted:
            _prestarted[program] = subprocess.Popen(
                [sys.executable, "-m", CHILD_MODULE, program, "-"], stdin=subprocess.PIPE,
                stdout=subprocess.PIPE, env=child_env(), start_new_session=True, text=True, bufsize=1)


def fork_programs(*programs: str) -> None:
    """From now on, `spawn` forks these programs from this process, which must have their modules
    imported (tools/child.py PRELOAD), instead of starting `python -m fcuemu.tools.child`."""
    _forked.update(programs)


def _discard_prestarted() -> None:
    """Children never adopted: end-of-file on their stdin ends them; SIGKILL any that lingers."""
    while _prestarted:
        proc = _prestarted.popitem()[1]
        try:
            proc.stdin.close()
            proc.wait(timeout=10.0)  # (it finishes its imports first: ~0.2 s)
        except (OSError, subprocess.TimeoutExpired):
            _signal_group(proc, signal.SIGKILL)
            proc.wait()


def _signal_group(proc: subprocess.Popen, sig: int) -> None:
    try:
        os.killpg(proc.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass
