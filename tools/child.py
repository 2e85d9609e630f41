"""`python -m fcuemu.tools.child PROGRAM ARGS...`: run a process entry so that it dies with its launcher.

The launcher passes FCUEMU_PARENT_PID; we arm PR_SET_PDEATHSIG (Linux) before the
program starts, and exit at once if the launcher is already gone. PROGRAM is
`sim`, `fcu`, `vserial` or `view`. With the single argument `-` (`PROGRAM -`, tools/launcher.py
`prestart`) it imports the program, then reads its arguments from stdin (one JSON list) and runs
it; end-of-file there instead (its launcher gave up or exited) ends it quietly, having done
nothing. However the launcher goes (Ctrl-C, SIGTERM, kill -9), the
program ends without a traceback: a stop in the middle of anything is a clean exit, and a closed
stdout (the launcher's pipe) is dropped.
"""

from __future__ import annotations

import os
import signal
import sys

from fcuemu.iolib.argtypes import quiet_stdout

# What a prestarted program imports while it waits for its arguments: the modules its entry
# loads only once the arguments are parsed (the bulk of its start-up).
PRELOAD: dict[str, tuple[str, ...]] = {
    "fcu": ("fcuemu.fcu.process",),
    "sim": ("fcuemu.sim.link", "fcuemu.sim.plant", "fcuemu.iolib.steplog", "fcuemu.iolib.snapshot"),
}


def die_with_parent() -> None:
    expected = os.environ.get("FCUEMU_PARENT_PID")
    if not expected:
        return
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if str(os.getppid()) != expected:  # the launcher died before the signal was armed
        os._exit(1)


def main() -> int:
    if len(sys.argv) < 2:
        print("usage: python -m fcuemu.tools.child sim|fcu|vserial|view ARGS...", file=sys.stderr)
        return 2
    return run(sys.argv[1], sys.argv[2:])


def run(program: str, argv: list[str]) -> int:
    """Run PROGRAM with its arguments (`["-"]`: take them from stdin); its exit status. Also the
    entry of a child forked from a launcher that has the program's modules imported
    (tools/launcher.py `fork_programs`)."""
    die_with_parent()
    if hasattr(signal, "SIGXFSZ"):  # a file-size limit makes a write fail (handled), not the process die
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    warm = argv == ["-"]
    entry = _entry(program)
    if entry is None:
        print(f"tools.child: unknown program {program!r}", file=sys.stderr)
        return 2
    if warm:
        preload(program)
        argv = _arguments_from_stdin()
        if argv is None:
            return 0
    try:
        return int(entry(argv) or 0)
    except KeyboardInterrupt:  # stopped (SIGTERM raised as an interrupt) in the middle of something
        return 0
    except BrokenPipeError:  # the launcher, reading our stdout, went first
        quiet_stdout()
        return 0


def _entry(program: str):
    if program == "sim":
        from fcuemu.sim.__main__ import main
    elif program == "fcu":
        from fcuemu.fcu.__main__ import main
    elif program == "vserial":
        from fcuemu.tools.vserial import main
    elif program == "view":
        from fcuemu.tools.view.cli import main
    else:
        return None
    return main


def preload(program: str) -> None:
    """Import what the program runs on before it has its arguments (its entry and PRELOAD)."""
    import importlib

    _entry(program)
    for module in PRELOAD.get(program, ()):
        importlib.import_module(module)


def _arguments_from_stdin() -> list[str] | None:
    """The JSON list of arguments on stdin's first line (None at end-of-file); stdin is then /dev/null."""
    import json

    line = sys.stdin.readline()
    fd = os.open(os.devnull, os.O_RDONLY)
    os.dup2(fd, 0)
    os.close(fd)
    if not line:
        return None
    try:
        argv = json.loads(line)
    except ValueError:
        argv = None
    if not isinstance(argv, list) or not all(isinstance(a, str) for a in argv):
        print(f"tools.child: {sys.argv[1]} -: stdin must carry a JSON list of arguments", file=sys.stderr)
        raise SystemExit(2)
    return argv


if __name__ == "__main__":
    sys.exit(main())
