"""`fcuemu`: one umbrella command; each subcommand lives in its own module.

A subcommand module provides ``add_arguments(parser)`` and ``run(args) -> int``.
Modules are imported only when their subcommand runs, so `fcuemu sitl` does not
pay for scipy or matplotlib.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys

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
    "view": ("fcuemu.tools.view.cli", "a flight in 3D with time-synced plots, from a log or live over MAVLink"),
}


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
    parser = argparse.ArgumentParser(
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
    selected = next((a for a in argv if not a.startswith("-")), None)
    available = _available()
    if selected not in available:
        selected = None
    parser = build_parser(selected)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    module = importlib.import_module(available[args.command][0])
    try:
        return int(module.run(args) or 0)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
