"""A child program forked from a launcher that has its modules imported: `ForkedProcess(argv)`.

An interpreter's start and the sim's or the fcu's imports cost ~0.17 s of CPU each, about a
quarter of a campaign's short PIL run; a campaign's run process (tools/campaign/runproc.py) has
them imported already (its zygote preloads tools.child.PRELOAD), so it forks its sim and fcu
instead (tools/launcher.py `fork_programs`). The child is what `python -m fcuemu.tools.child
PROGRAM ARGS...` would be: its own process group (in our session: a campaign stops a run's
session, children and all), stdin on /dev/null, stdout a pipe to us, stderr ours,
no other descriptor of ours, signals as a fresh interpreter has them, FCUEMU_PARENT_PID set; it
runs `tools.child.run` and leaves with `os._exit` (none of our exit handlers run in it). Its
command line (`ps`) reads as the exec'd child's would, cut to the length of ours (setproctitle).

`ForkedProcess` has the part of `subprocess.Popen` that ProcessGroup uses: pid, stdout, stdin
(None), returncode, poll(), wait(timeout), kill().
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time


class ForkedProcess:
    def __init__(self, argv: list[str]):
        """`argv`: what the exec'd child would get after `-m fcuemu.tools.child`: PROGRAM ARGS..."""
        r, w = os.pipe()
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:  # the child; its exit status and output are what the tests see
            os.close(r)
            _child(argv, w, parent)
        os.close(w)
        try:  # its own process group at once, whichever of the two gets there first
            os.setpgid(pid, pid)
        except OSError:  # it has already made it (or died)
            pass
        self.pid = pid
        self.args = argv
        self.stdin = None
        self.stderr = None
        self.stdout = open(r, "r", buffering=1, encoding="utf-8", errors="replace")  # as Popen's text pipe
        self.returncode: int | None = None
        self._lock = threading.Lock()

    def poll(self) -> int | None:
        if self.returncode is None and self._lock.acquire(blocking=False):
            try:
                self._reap(os.WNOHANG)
            finally:
                self._lock.release()
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        if timeout is None:
            with self._lock:
                while self.returncode is None:
                    self._reap(0)
            return self.returncode
        deadline = time.monotonic() + timeout
        delay = 0.0005
        while self.poll() is None:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise subprocess.TimeoutExpired(self.args, timeout)
            time.sleep(min(delay, remaining))
            delay = min(delay * 2, 0.05)
        return self.returncode

    def kill(self) -> None:
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    def _reap(self, flags: int) -> None:
        if self.returncode is not None:
            return
        try:
            pid, status = os.waitpid(self.pid, flags)
        except ChildProcessError:  # reaped elsewhere: its status is gone
            self.returncode = -1
            return
        if pid == self.pid:
            self.returncode = os.waitstatus_to_exitcode(status)


def _child(argv: list[str], stdout_fd: int, parent: int) -> None:
    rc = 1
    try:
        os.setpgid(0, 0)
        os.dup2(stdout_fd, 1)
        devnull = os.open(os.devnull, os.O_RDONLY)
        os.dup2(devnull, 0)
        os.closerange(3, _fd_limit())  # ours: the other children's pipes, sockets, logs
        signal.signal(signal.SIGINT, signal.default_int_handler)
        for s in (signal.SIGTERM, signal.SIGHUP, signal.SIGCHLD):
            signal.signal(s, signal.SIG_DFL)
        signal.signal(signal.SIGPIPE, signal.SIG_IGN)
        # Fresh stream objects: a thread of ours may have held the old ones' locks at the fork.
        sys.stdin = open(0, "r", closefd=False)
        sys.stdout = open(1, "w", buffering=1, closefd=False)
        sys.stderr = open(2, "w", buffering=1, closefd=False)
        os.environ["FCUEMU_PARENT_PID"] = str(parent)
        sys.argv = ["fcuemu.tools.child", *argv]
        _title(["python", "-m", "fcuemu.tools.child", *argv])  # without the path: the program fits
        from fcuemu.tools.child import run

        rc = run(argv[0], argv[1:])
    except SystemExit as e:  # as the interpreter ends an exec'd child: a message is said, status 1
        if isinstance(e.code, int) or e.code is None:
            rc = e.code or 0
        else:
            print(e.code, file=sys.stderr)
            rc = 1
    except BaseException:  # noqa: BLE001 - said on stderr, status 1, as an exec'd child would
        import traceback

        traceback.print_exc()
        rc = 1
    finally:
        for f in (sys.stdout, sys.stderr):
            try:
                f.flush()
            except (OSError, ValueError):
                pass
        os._exit(rc)


def _title(argv: list[str]) -> None:
    """Show the command line an exec'd child would have (`ps`, /proc/PID/cmdline), cut to the space
    our own had; the environment stays as it was (runs and their children are found by it)."""
    os.environ["SPT_NOENV"] = "1"
    import setproctitle

    setproctitle.setproctitle(" ".join(argv))


def _fd_limit() -> int:
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_NOFILE)[0]
        return soft if 0 < soft < (1 << 20) else 1 << 16
    except (ImportError, OSError, ValueError):
        return 1 << 16
