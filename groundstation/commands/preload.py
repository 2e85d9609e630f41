"""What a command can check without a vehicle, checked before the link is opened.

Files are read and parsed first (a mission to upload, a parameter file to load or compare), files
to be written must have a place to go (a download, `param save`, the session's tlog), and the
arguments that need no vehicle to judge are judged (a mode name, `wait` conditions, `goto`
coordinates, a parameter value): a bad one exits 64 (usage) or 5 (file) at once, instead of
after connecting, or as "no vehicle". What was read is kept in `a.preloaded` for the handler.
"""

from __future__ import annotations

import math
import os

from ..files import paramfile, planfile
from ..protocols import conditions, modes
from ..session import EXIT_FILE, EXIT_USAGE, GcsError


def _writable(path: str, what: str) -> None:
    """The directory `path` goes into exists and takes files (nothing is created)."""
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise GcsError(EXIT_FILE, f"cannot write {what} {path}: no directory {d}")
    if not os.access(d, os.W_OK | os.X_OK):
        raise GcsError(EXIT_FILE, f"cannot write {what} {path}: {d} is not writable")
    if os.path.isdir(path):
        raise GcsError(EXIT_FILE, f"cannot write {what} {path}: a directory")


def _read_plan(path: str):
    try:
        return planfile.load(path)
    except planfile.PlanError as e:
        raise GcsError(EXIT_FILE, str(e)) from None


def _read_params(path: str):
    try:
        return paramfile.load(path)
    except paramfile.ParamFileError as e:
        raise GcsError(EXIT_FILE, str(e)) from None


def preload(a) -> None:
    """Check and read what command `a` needs, before any link exists; GcsError (64 or 5) otherwise."""
    got = {}
    cmd = a.command
    sub = getattr(a, "mission_command", None) or getattr(a, "param_command", None)
    if cmd == "mission" and sub == "upload":
        got["mission"] = _read_plan(a.file)
    elif cmd == "mission" and sub == "download" and a.file:
        if a.format is None:
            try:
                planfile.detect_format(a.file)
            except planfile.PlanError as e:
                raise GcsError(EXIT_USAGE, str(e)) from None
        _writable(a.file, "the mission to")
    elif cmd in ("fence", "rally"):
        sub = getattr(a, f"{cmd}_command", None)
        if sub == "upload":
            from .cmd_fence import load_items

            got["items"] = load_items(cmd, a.file)
        elif sub == "download" and a.file:
            _writable(a.file, f"the {cmd} to")
    elif cmd == "snapshot":
        sub = getattr(a, "snapshot_command", None)
        if sub == "load" and a.file:
            from fcuemu.iolib import snapshot as snap

            try:
                got["snapshot"] = snap.read(a.file)
            except snap.SnapshotError as e:
                raise GcsError(EXIT_FILE, str(e)) from None
        elif sub == "load" and a.slot is None:
            raise GcsError(EXIT_USAGE, "give FILE or --slot N")
        elif sub == "save" and a.file:
            _writable(a.file, "the snapshot to")
    elif cmd == "param" and sub in ("load", "diff"):
        got["params"] = _read_params(a.file)
    elif cmd == "param" and sub == "save":
        _writable(a.file, "the parameters to")
    elif cmd == "param" and sub == "set":
        try:
            value = float(a.value)
        except ValueError:
            raise GcsError(EXIT_USAGE, f"{a.name}: {a.value!r} is not a number") from None
        if not math.isfinite(value):
            raise GcsError(EXIT_USAGE, f"{a.name}: {a.value!r} is not a finite number")
    elif cmd == "mode":
        try:
            got["mode"] = modes.normalize(a.name)
        except modes.UnknownMode as e:
            raise GcsError(EXIT_USAGE, str(e)) from None
    elif cmd == "wait":
        try:
            got["conditions"] = conditions.parse_all(a.conditions)
        except conditions.ConditionError as e:
            raise GcsError(EXIT_USAGE, str(e)) from None
    elif cmd == "goto" and a.ned is None:
        if a.coords is None or len(a.coords) != 3:
            raise GcsError(EXIT_USAGE, "goto needs LAT LON ALT, or --ned N E D")
        lat, lon, _ = a.coords
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise GcsError(EXIT_USAGE, f"{lat:g}, {lon:g} is not a latitude, longitude (LAT in [-90, 90], "
                                       "LON in [-180, 180])")
    if cmd not in ("log", "plot") and not getattr(a, "no_vehicle", False) and not getattr(a, "no_tlog", True):
        if a.tlog:
            _writable(a.tlog, "the session log")
        elif a.log_dir and os.path.exists(a.log_dir) and not os.path.isdir(a.log_dir):
            raise GcsError(EXIT_FILE, f"--log-dir {a.log_dir}: not a directory")
    if cmd == "plot" and a.output:
        _writable(a.output, "the plot to")
    if cmd not in ("log", "plot"):
        from ..session import _session_key

        _session_key(a)  # a key named by @FILE that cannot be read: exit 5 now
    a.preloaded = got

