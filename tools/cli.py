"""`fcuemu`: one umbrella command; each subcommand lives in its own module.

A subcommand module provides ``add_arguments(parser)`` and ``run(args) -> int``.
Modules are imported only when their subcommand runs, so `fcuemu sitl` does not
pay for scipy or matplotlib.

What a user can get wrong ends in one line on stderr and exit status 2, never a traceback:
options are checked by their argparse types (iolib.argtypes), files and values raise
InputError (scenario, campaign, airframe, parameter files, link specs, keys) before anything
starts. Ctrl-C is status 130; a closed stdout (`fcuemu campaign f.toml --list | head`) ends
quietly with 141, as a program killed by SIGPIPE.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys

from fcuemu.iolib.argtypes import InputError, Parser, fail, quiet_stdout

# name -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "sitl": ("fcuemu.tools.sitl", "run a simulated vehicle (sim + fcu processes) ready for mavsdk and gcs"),
    "fcu": ("fcuemu.tools.fcu_cmd", "run the firmware process alone"),
    "sim": ("fcuemu.tools.sim_cmd", "run the physics process alone"),
    "vserial": ("fcuemu.tools.vserial", "create a virtual null-modem pair of serial ports (ptys)"),
    "replay": ("fcuemu.tools.replay", "open-loop replay of rotor speeds through the plant"),
    "pil": ("fcuemu.tools.pil.cli", "PIL-style lockstep verification: MIL against the fcu process"),
    "analyze": ("fcuemu.tools.analyze.cli", "step, linear and open-loop response studies"),
    "tune": ("fcuemu.tools.tune", "automatic gain tuning on simulated responses"),
    "campaign": ("fcuemu.tools.campaign.cli", "many lockstep runs across cores or a Ray cluster"),
    "bench": ("fcuemu.tools.bench.cli", "measure speed and write BENCHMARKS.md"),
    "soak": ("fcuemu.tools.soak.cli", "fault and fuzz figures against a running vehicle (RELIABILITY.md)"),
    "view": ("fcuemu.tools.view.cli", "a flight in 3D with time-synced plots, from a log or live over MAVLink"),
}
# Subcommands that start these programs: their interpreters start (and import) while the command
# still parses and checks its arguments (tools/launcher.py `prestart`); the first heartbeat comes sooner.
PRESTART: dict[str, tuple[str, ...]] = {"sitl": ("fcu",)}
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141


class _LazyHelpFormatter(argparse.RawDescriptionHelpFormatter):
    pass


def _available() -> dict[str, tuple[str, str]]:
    """Subcommands whose module exists in this checkout."""
    found = {}
    for name, (module, text) in SUBCOMMANDS.items():
        try:
            spec = importlib.util.find_spec(module)
        except ModuleNotFoundError:  # its package is not there either
            spec = None
        if spec is not None:
            found[name] = (module, text)
    return found


def build_parser(selected: str | None = None) -> argparse.ArgumentParser:
    parser = Parser(
        prog="fcuemu",
        description="MAVLink quadcopter flight-controller emulator.",
        formatter_class=_LazyHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, text) in _available().items():
        p = sub.add_parser(name, help=text, description=text)
        if name == selected:
            importlib.import_module(module).add_arguments(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        return _main(argv)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        quiet_stdout()
        return EXIT_BROKEN_PIPE


def _main(argv: list[str]) -> int:
    selected = next((a for a in argv if not a.startswith("-")), None)
    if selected in PRESTART and not {"-h", "--help"} & set(argv):
        from .launcher import prestart

        prestart(*PRESTART[selected])
    available = _available()
    if selected not in available:
        selected = None
    parser = build_parser(selected)
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help (0) or a usage error, already printed in one line
        return int(e.code or 0) if not isinstance(e.code, str) else fail("fcuemu", e.code, EXIT_USAGE)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    module = importlib.import_module(available[args.command][0])
    try:
        return int(module.run(args) or 0)
    except InputError as e:
        return fail(f"fcuemu {args.command}", e, EXIT_USAGE)
    except SystemExit as e:  # a module's `raise SystemExit("message")`: the message, in one line
        if isinstance(e.code, str):
            return fail(f"fcuemu {args.command}", e.code.removeprefix(f"fcuemu {args.command}: "), EXIT_USAGE)
        return int(e.code or 0)


if __name__ == "__main__":
    sys.exit(main())
