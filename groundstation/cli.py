"""`gcs`: the command line. Argument parsing, dispatch to the handlers, exit codes, --json output.

Every handler takes a Session (the open link and the protocol clients) and the parsed
arguments, prints its human-readable text through `s.out`, and returns the JSON
document of its result; failures raise GcsError with an exit code. `gcs shell` runs
the same handlers on the same parser, one line at a time (commands/shell.py). The handlers live
in commands/cmd_*.py, one module per command group; the command tree and the usage error in
commands/tree.py; running one parsed command (the session, the handler, the document or the
error report) in commands/dispatch.py; the shared plumbing (Output, Session, GcsError, the
exit codes) in session.py.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys

from fcuemu.iolib import argtypes as at
from fcuemu.iolib.wire import GCS_PORT

from .commands.cmd_console import cmd_nsh
from .commands.cmd_flight import cmd_arm, cmd_disarm, cmd_goto, cmd_hold, cmd_land, cmd_mode, cmd_rtl, cmd_takeoff
from .commands.cmd_logs import cmd_log, cmd_plot
from .commands.cmd_fence import (cmd_fence_clear, cmd_fence_download, cmd_fence_upload, cmd_rally_clear,
                                 cmd_rally_download, cmd_rally_upload)
from .commands.cmd_mission import (cmd_mission_clear, cmd_mission_download, cmd_mission_start, cmd_mission_status,
                                   cmd_mission_upload)
from .commands.cmd_params import (cmd_param_diff, cmd_param_get, cmd_param_list, cmd_param_load, cmd_param_save,
                                  cmd_param_set)
from .commands.cmd_signing import cmd_signing_disable, cmd_signing_key, cmd_signing_setup
from .commands.cmd_snapshot import cmd_snapshot_load, cmd_snapshot_reset, cmd_snapshot_save
from .commands.cmd_status import cmd_link, cmd_status, cmd_vehicles, cmd_wait, cmd_watch
from .commands.dispatch import command_label, run_parsed
from .commands.shell import Shell
from .commands.tree import COMMAND_TREE, Parser, UsageError
from .protocols import modes
from .session import (EXIT_FILE, EXIT_INTERRUPTED, EXIT_LINK_LOST, EXIT_NO_VEHICLE, EXIT_OK, EXIT_REFUSED,
                      EXIT_TIMEOUT, EXIT_USAGE, GcsError, Output, Session, open_session)

__all__ = [  # the command line's names, for scripts and tests (from here, session.py and commands/)
    "EXIT_OK", "EXIT_REFUSED", "EXIT_NO_VEHICLE", "EXIT_TIMEOUT", "EXIT_LINK_LOST", "EXIT_FILE", "EXIT_USAGE",
    "EXIT_INTERRUPTED", "DEFAULT_URL", "COMMAND_TREE", "GcsError", "UsageError", "Parser", "Output", "Session",
    "open_session", "build_parser", "command_label", "run_parsed", "main",
]

FENCE_COMMANDS = {("fence", "upload"): cmd_fence_upload, ("fence", "download"): cmd_fence_download,
                  ("fence", "clear"): cmd_fence_clear, ("rally", "upload"): cmd_rally_upload,
                  ("rally", "download"): cmd_rally_download, ("rally", "clear"): cmd_rally_clear}
DEFAULT_URL = f"udpin:0.0.0.0:{GCS_PORT}"
EXIT_BROKEN_PIPE = 141  # stdout closed by its reader (as a program killed by SIGPIPE)


# -- the shell: the same parser and handlers, one line at a time -----------------------------------
def cmd_shell(s: Session, a) -> dict:
    code = Shell(s, build_parser()).run()
    return {"_exit": code, "_no_document": True}


# -- the parser ---------------------------------------------------------------------------------
def _add(sub, name, handler, parents, help_, **kw):
    p = sub.add_parser(name, help=help_, description=help_, parents=parents, **kw)
    p.set_defaults(handler=handler, command_path=name)
    return p


def build_parser() -> Parser:
    common = Parser(add_help=False)
    common.add_argument("--json", action="store_true", default=argparse.SUPPRESS,
                        help="print one JSON document on stdout (for scripts)")
    p = Parser(prog="gcs", description="A terminal ground station for PX4-like MAVLink vehicles.",
               epilog="exit codes: 0 ok, 1 refused by the vehicle, 2 no vehicle, 3 timeout, 4 vehicle/link lost, "
                      "5 file error, 64 usage, 130 interrupted. See groundstation/README.md.")
    p.add_argument("--connect", "-c", default=os.environ.get("GCS_CONNECT", DEFAULT_URL), metavar="URL",
                   help="MAVLink connection: udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, "
                        f"DEVICE[:BAUD] (default {DEFAULT_URL}, or $GCS_CONNECT)")
    p.add_argument("--baud", type=at.int_range(1, 100_000_000), default=None, help="serial baud rate (default 57600, or :BAUD in the URL)")
    p.add_argument("--sysid", type=at.int_range(1, 255), default=os.environ.get("GCS_SYSID") or None,
                   help="vehicle system id, when several share the link (or $GCS_SYSID)")
    p.add_argument("--connect-timeout", type=at.positive, default=10.0, metavar="S",
                   help="how long to wait for the vehicle (default 10 s)")
    p.add_argument("--json", action="store_true", default=False, help="print one JSON document on stdout")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bars")
    p.add_argument("--log-dir", default=None, metavar="DIR", help="where session .tlog files go "
                   "(default $GCS_LOG_DIR or ~/.local/state/gcs/logs)")
    p.add_argument("--tlog", default=None, metavar="FILE", help="write this session's .tlog to FILE")
    p.add_argument("--no-tlog", action="store_true", help="do not write a .tlog for this session")
    p.add_argument("--signing-key", default=os.environ.get("GCS_SIGNING_KEY") or None, metavar="KEY",
                   help="MAVLink 2 signing key: 64 hex digits, @FILE, or a passphrase (default $GCS_SIGNING_KEY, "
                        "else the key file of `gcs signing`)")
    p.add_argument("--no-signing", action="store_true", help="do not sign, even if a key file exists")
    p.add_argument("--retries", type=at.int_range(0, 100), default=None, metavar="N",
                   help="retransmissions per step for commands, parameters and missions (lossy links)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    c = [common]

    def tmo(parser, default):
        parser.add_argument("--timeout", type=at.positive, default=default, metavar="S",
                            help=f"how long to wait for the vehicle's answer / state (default {default:g} s)")

    x = _add(sub, "status", cmd_status, c, "one-screen summary of the vehicle")
    tmo(x, 2.0)
    x = _add(sub, "watch", cmd_watch, c, "live dashboard, refreshed until Ctrl-C")
    x.add_argument("--interval", type=at.number(0.01, 3600), default=0.5, metavar="S",
                   help="refresh period (default 0.5 s)")
    x.add_argument("--count", type=at.non_negative_int, default=0, metavar="N", help="stop after N frames")
    x.add_argument("--duration", type=at.non_negative, default=0.0, metavar="S", help="stop after S seconds")
    x.add_argument("--texts", type=at.int_range(0, 100), default=5, metavar="N", help="status texts shown (default 5)")
    x = _add(sub, "arm", cmd_arm, c, "arm the motors")
    x.add_argument("--force", action="store_true", help="skip the pre-arm checks (PX4 magic 21196)")
    tmo(x, 5.0)
    x = _add(sub, "disarm", cmd_disarm, c, "disarm the motors")
    x.add_argument("--force", action="store_true", help="disarm even in the air (the vehicle falls)")
    tmo(x, 5.0)
    x = _add(sub, "takeoff", cmd_takeoff, c, "take off (AUTO.TAKEOFF) to ALT m above home (default MIS_TAKEOFF_ALT)")
    x.add_argument("alt", nargs="?", type=at.number(-1000, 100_000), default=None, help="altitude above home, m")
    x.add_argument("--wait", action="store_true", help="wait until the takeoff altitude is reached")
    x.add_argument("--wait-timeout", type=at.positive, default=60.0, metavar="S")
    tmo(x, 5.0)
    for name, fn, text in (("land", cmd_land, "land here (AUTO.LAND)"),
                           ("rtl", cmd_rtl, "return to launch (AUTO.RTL)")):
        x = _add(sub, name, fn, c, text)
        x.add_argument("--wait", action="store_true", help="wait until landed")
        x.add_argument("--disarmed", action="store_true", help="with --wait: also wait for the auto-disarm")
        x.add_argument("--wait-timeout", type=at.positive, default=120.0, metavar="S")
        tmo(x, 5.0)
    x = _add(sub, "nsh", cmd_nsh, c, "the vehicle's MAVLink shell (PX4 nsh): run LINEs, or read them from stdin")
    x.add_argument("lines", nargs="*", metavar="LINE", help="e.g. 'ver all' 'param show MPC_*' 'listener vehicle_status'")
    tmo(x, 10.0)
    x = _add(sub, "hold", cmd_hold, c, "hold position (AUTO.LOITER)")
    tmo(x, 5.0)
    x = _add(sub, "mode", cmd_mode, c, "set the flight mode (PX4 names: " + ", ".join(modes.COMMAND_MODES[:10]) + ")")
    x.add_argument("name", metavar="NAME", help="PX4 mode name or alias (HOLD, RTL, LAND, MISSION, POSITION...)")
    tmo(x, 5.0)
    x = _add(sub, "goto", cmd_goto, c, "fly to a position and hold there (DO_REPOSITION)")
    x.add_argument("coords", nargs="*", type=at.number(), metavar="LAT LON ALT",
                   help="latitude, longitude (deg), altitude (m above home; --amsl for AMSL)")
    x.add_argument("--ned", nargs=3, type=at.number(), metavar=("N", "E", "D"), default=None,
                   help="target in metres north, east, down of home instead")
    x.add_argument("--amsl", action="store_true", help="ALT is above mean sea level")
    x.add_argument("--yaw", type=at.number(-360, 360), default=None, metavar="DEG", help="heading at the target")
    x.add_argument("--speed", type=at.positive, default=None, metavar="M/S", help="ground speed")
    x.add_argument("--wait", action="store_true", help="wait until arrived")
    x.add_argument("--radius", type=at.positive, default=1.0, metavar="M", help="arrival radius for --wait (default 1 m)")
    x.add_argument("--wait-timeout", type=at.positive, default=120.0, metavar="S")
    tmo(x, 5.0)

    m = _add(sub, "mission", None, c, "mission upload / download / clear / start / status")
    msub = m.add_subparsers(dest="mission_command", metavar="ACTION", parser_class=Parser)
    msub.required = True
    x = _add(msub, "upload", cmd_mission_upload, c, "upload a .plan or QGC WPL 110 file")
    x.add_argument("file", metavar="FILE")
    x.add_argument("--verify", action="store_true", help="download again and compare")
    x = _add(msub, "download", cmd_mission_download, c, "download the vehicle's mission (to FILE, or print it)")
    x.add_argument("file", nargs="?", metavar="FILE", help=".plan or .waypoints (QGC WPL 110)")
    x.add_argument("--format", choices=("plan", "wpl"), default=None, help="file format (default: from the name)")
    _add(msub, "clear", cmd_mission_clear, c, "delete the vehicle's mission")
    x = _add(msub, "start", cmd_mission_start, c, "start the mission (AUTO.MISSION); arm first")
    x.add_argument("--first", type=at.int_range(0, 65535), default=0, metavar="SEQ", help="start at item SEQ")
    x.add_argument("--wait", action="store_true", help="wait until the mission is complete")
    x.add_argument("--wait-timeout", type=at.positive, default=600.0, metavar="S")
    tmo(x, 5.0)
    x = _add(msub, "status", cmd_mission_status, c, "current item, total, mission state")
    tmo(x, 3.0)

    for kind, what, section in (("fence", "geofence", "geoFence"), ("rally", "rally points", "rallyPoints")):
        fp = _add(sub, kind, None, c, f"the {what}: upload / download / clear (a .plan file's {section} section)")
        fsub = fp.add_subparsers(dest=f"{kind}_command", metavar="ACTION", parser_class=Parser)
        fsub.required = True
        x = _add(fsub, "upload", FENCE_COMMANDS[kind, "upload"], c, f"upload the {section} section of a .plan FILE")
        x.add_argument("file", metavar="FILE")
        x = _add(fsub, "download", FENCE_COMMANDS[kind, "download"], c,
                 f"download the vehicle's {what} (to a .plan FILE, or print it)")
        x.add_argument("file", nargs="?", metavar="FILE")
        _add(fsub, "clear", FENCE_COMMANDS[kind, "clear"], c, f"delete the vehicle's {what}")

    pp = _add(sub, "param", None, c, "parameters: list / get / set / save / load / diff")
    psub = pp.add_subparsers(dest="param_command", metavar="ACTION", parser_class=Parser)
    psub.required = True
    x = _add(psub, "list", cmd_param_list, c, "list parameters (PATTERN: prefix or shell wildcard, e.g. MPC_*)")
    x.add_argument("pattern", nargs="?", metavar="PATTERN")
    x = _add(psub, "get", cmd_param_get, c, "read parameters")
    x.add_argument("names", nargs="+", metavar="NAME")
    x.add_argument("-v", "--verbose", action="store_true", help="show the type")
    x = _add(psub, "set", cmd_param_set, c, "set a parameter (checks the vehicle's echo)")
    x.add_argument("name", metavar="NAME")
    x.add_argument("value", metavar="VALUE")
    x = _add(psub, "save", cmd_param_save, c, "save all parameters to a QGroundControl .params file")
    x.add_argument("file", metavar="FILE")
    x.add_argument("pattern", nargs="?", metavar="PATTERN", help="only these")
    x = _add(psub, "load", cmd_param_load, c, "set the parameters of a .params (QGC), NAME VALUE or JSON file")
    x.add_argument("file", metavar="FILE")
    x = _add(psub, "diff", cmd_param_diff, c, "compare the vehicle with a parameter file (exit 1 if they differ)")
    x.add_argument("file", metavar="FILE")

    sn = _add(sub, "snapshot", None, c, "lockstep fcuemu vehicles: save / load the complete state, reset to the start")
    snsub = sn.add_subparsers(dest="snapshot_command", metavar="ACTION", parser_class=Parser)
    snsub.required = True
    for name, fn, text in (("save", cmd_snapshot_save, "save the state now into a slot (and to FILE)"),
                           ("load", cmd_snapshot_load, "continue from FILE or a slot (paused there)")):
        x = _add(snsub, name, fn, c, text)
        x.add_argument("file", nargs="?", metavar="FILE", help="a snapshot file on this machine")
        x.add_argument("--slot", type=int, default=0 if name == "save" else None, metavar="N",
                       help="the vehicle's slot" + (" (default 0)" if name == "save" else ""))
        x.add_argument("--snapshot-dir", default=None, metavar="DIR",
                       help="the vehicle's snapshot directory (default: fcuemu's for its system id)")
    _add(snsub, "reset", cmd_snapshot_reset, c, "back to the state just after start (paused)")
    x = _add(sub, "link", cmd_link, c, "link quality: message rates, packet loss, round-trip time")
    x.add_argument("--duration", type=at.positive, default=3.0, metavar="S", help="measuring time (default 3 s)")
    sg = _add(sub, "signing", None, c, "MAVLink 2 signing: setup / key / disable (authentication, not encryption)")
    ssub = sg.add_subparsers(dest="signing_command", metavar="ACTION", parser_class=Parser)
    ssub.required = True
    for name, fn, text in (("setup", cmd_signing_setup, "give the vehicle a new key (SETUP_SIGNING; a trusted "
                                                         "link: serial, or marked trusted) and keep it here"),
                           ("disable", cmd_signing_disable, "turn signing off on the vehicle (and forget the key)")):
        x = _add(ssub, name, fn, c, text)
        if name == "setup":
            x.add_argument("key", nargs="?", metavar="KEY", help="64 hex digits, @FILE or a passphrase "
                                                                 "(default: a new random key)")
            x.add_argument("--passphrase", default=None, metavar="TEXT", help="key = SHA-256(TEXT), as MAVProxy")
            x.add_argument("--no-save", action="store_true", help="do not write the key file")
            x.add_argument("--show", action="store_true", help="print the key in hex")
        else:
            x.add_argument("--keep-key", action="store_true", help="keep the local key file")
        x.add_argument("--key-file", default=None, metavar="FILE", help="the local key file "
                                                                        "(default $GCS_SIGNING_KEY_FILE or "
                                                                        "~/.local/state/gcs/signing.key)")
        x.add_argument("--tries", type=at.int_range(1, 100), default=3, metavar="N",
                       help="send SETUP_SIGNING up to N times")
        tmo(x, 6.0)
    x = _add(ssub, "key", cmd_signing_key, c, "show, set (KEY, --passphrase, --generate) or --clear the local key")
    x.set_defaults(no_vehicle=True)
    x.add_argument("key", nargs="?", metavar="KEY", help="64 hex digits, @FILE or a passphrase")
    x.add_argument("--passphrase", default=None, metavar="TEXT")
    x.add_argument("--generate", action="store_true", help="a new random key")
    x.add_argument("--clear", action="store_true", help="delete the key file")
    x.add_argument("--show", action="store_true", help="print the key in hex")
    x.add_argument("--key-file", default=None, metavar="FILE")
    x = _add(sub, "wait", cmd_wait, c, "wait until conditions hold, e.g. mode=AUTO.LOITER alt>9.5 landed")
    x.add_argument("conditions", nargs="+", metavar="CONDITION")
    tmo(x, 60.0)
    x = _add(sub, "vehicles", cmd_vehicles, c, "list the vehicles heard on the link")
    x.add_argument("--listen", type=at.positive, default=1.5, metavar="S", help="listen this long (default 1.5 s)")
    x = _add(sub, "log", cmd_log, c, "session logs: list, last (path of the newest), info [FILE]")
    x.add_argument("action", nargs="?", choices=("list", "last", "info"), default="list")
    x.add_argument("file", nargs="?", metavar="FILE")
    x = _add(sub, "plot", cmd_plot, c,
             "plot fields of a .tlog to a PNG, e.g. ATTITUDE.roll GLOBAL_POSITION_INT.relative_alt")
    x.add_argument("log", metavar="LOG")
    x.add_argument("fields", nargs="+", metavar="FIELD", help="MESSAGE.field or MESSAGE.field[i]")
    x.add_argument("-o", "--output", default=None, metavar="PNG", help="output file (default LOG with .png)")
    x.add_argument("--from-sysid", dest="plot_sysid", type=at.int_range(1, 255), default=None, metavar="N",
                   help="only messages from system N (default: all but the ground station's)")
    _add(sub, "shell", cmd_shell, c, "interactive shell: the same commands, history, completion, live status line")
    return p


def main(argv=None) -> int:
    if hasattr(signal, "SIGXFSZ"):  # a file-size limit makes a write fail (exit 5), not gcs die
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    parser = build_parser()
    try:
        a = parser.parse_args(argv)
    except UsageError as e:
        sys.stderr.write(f"{e} (try gcs --help, or gcs COMMAND --help)\n")
        return EXIT_USAGE
    except SystemExit as e:  # --help
        return int(e.code or 0)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    out = Output(a.json, a.quiet)
    try:
        return run_parsed(a, None, out)
    except KeyboardInterrupt:
        out.end_progress()
        sys.stderr.write("gcs: interrupted\n")
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # `gcs param list | head`: the reader is gone, nothing more to say
        at.quiet_stdout()
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
