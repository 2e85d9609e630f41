"""`python -m fcuemu.tools.campaign.zygote`: a single-threaded, pre-imported fork server for run processes.

Importing the firmware, the plant, pymavlink and numpy costs about a second; a MIL run of a
short scenario takes less. So an engine starts one zygote, which imports all that once, and
forks one fresh process per run attempt (a fork of a single-threaded process is safe, and
each run starts from the same just-imported state; nothing a run does outlives it).

Protocol (JSON lines; requests on stdin, events on stdout):
  -> {"op": "run", "key": K, "spec": {...}, "scratch": DIR, "engine_pid": P}
  <- {"event": "ready", "pid": ZYGOTE_PID}                    once, after the imports
  <- {"event": "started", "key": K, "pid": RUN_PID}
  <- {"event": "exit", "key": K, "pid": RUN_PID, "code": C}   C < 0: killed by signal -C
The zygote dies with its engine (PR_SET_PDEATHSIG via FCUEMU_PARENT_PID, EOF on stdin, or a
broken pipe on stdout), and its run processes die with it (runproc arms PR_SET_PDEATHSIG against
the zygote); before it exits it SIGKILLs the runs still going and what they started, and removes
the scratch directory of every run it forked (a dead engine never will).
"""

from __future__ import annotations

import json
import os
import select
import signal
import sys


class EngineGone(Exception):
    pass


def _emit(ev: dict) -> None:
    try:
        os.write(1, (json.dumps(ev) + "\n").encode())
    except OSError as e:  # EPIPE: nobody reads us any more
        raise EngineGone(str(e)) from None


def _shutdown(children: dict, scratches: list) -> None:
    """The engine is gone or done: SIGKILL every run still going and whatever it started, and
    remove the scratch directory of every run this server forked (the engine removes each one it
    collects; the rest it never will)."""
    import shutil

    from fcuemu.tools.campaign.execute import sweep

    for pid in list(children):
        try:
            os.killpg(pid, signal.SIGKILL) if os.getpgid(pid) == pid else os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        sweep(pid, signal.SIGKILL)
    for scratch in scratches:
        shutil.rmtree(scratch, ignore_errors=True)


def serve() -> int:
    from fcuemu.tools.child import die_with_parent

    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the engine decides what a Ctrl-C stops
    children: dict[int, object] = {}  # pid -> key, the runs still going
    scratches: list[str] = []  # the scratch directory of every run forked

    def on_term(*_):
        _shutdown(children, scratches)
        os._exit(1)

    signal.signal(signal.SIGTERM, on_term)
    from fcuemu.tools.campaign import runproc  # noqa: F401,E402  - the preload: every import a run needs
    from fcuemu.tools.child import preload

    for program in runproc.FORKED:  # and its sim and fcu: a run forks them (tools/forked.py)
        preload(program)

    try:
        _emit({"event": "ready", "pid": os.getpid()})
        _loop(children, scratches)
    except EngineGone:
        pass
    _shutdown(children, scratches)
    return 0


def _loop(children: dict, scratches: list) -> None:
    from fcuemu.tools.campaign import runproc

    buf = b""
    stdin = 0
    while True:
        while True:  # reap
            try:
                pid, status = os.waitpid(-1, os.WNOHANG)
            except ChildProcessError:
                break
            if pid == 0:
                break
            key = children.pop(pid, None)
            _emit({"event": "exit", "key": key, "pid": pid, "code": os.waitstatus_to_exitcode(status)})
        try:
            ready, _, _ = select.select([stdin], [], [], 0.02)
        except InterruptedError:
            continue
        if not ready:
            continue
        chunk = os.read(stdin, 1 << 20)
        if not chunk:  # the engine is gone or done
            return
        buf += chunk
        while b"\n" in buf:
            line, buf = buf.split(b"\n", 1)
            if not line.strip():
                continue
            req = json.loads(line)
            if req.get("op") != "run":
                continue
            pid = os.fork()
            if pid == 0:  # the run process
                try:
                    signal.signal(signal.SIGINT, signal.SIG_DFL)
                    signal.signal(signal.SIGTERM, signal.SIG_DFL)
                    devnull = os.open(os.devnull, os.O_RDWR)
                    os.dup2(devnull, 0)
                    os.close(devnull)
                    runproc.main(req["spec"], req["scratch"], int(req["engine_pid"]))
                except BaseException:  # noqa: BLE001 - to the run's log (stderr is run.log by now)
                    import traceback

                    traceback.print_exc()
                finally:
                    os._exit(70)
            children[pid] = req["key"]
            scratches.append(req["scratch"])
            _emit({"event": "started", "key": req["key"], "pid": pid})


if __name__ == "__main__":
    sys.exit(serve())
