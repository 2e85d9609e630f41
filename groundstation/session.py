"""The shared plumbing of the `gcs` commands: exit codes, GcsError, the output (text, progress, JSON),
the Session (the open link and the protocol clients) and the helpers every command group uses.
"""

from __future__ import annotations

import math
import sys
import time

from pymavlink.dialects.v20 import common as mavlink

from .commands import dashboard
from .files import keyfile, logs
from .link.connection import Link
from .link.errors import LinkError, NoVehicle
from .protocols import modes
from .protocols.commands import ACCEPTED, CommandClient
from .protocols.mission import MissionClient
from .protocols.params import ParamClient

# Exit codes (documented in groundstation/README.md).
EXIT_OK = 0
EXIT_REFUSED = 1  # the vehicle refused (MAV_RESULT / MAV_MISSION_RESULT / param echo) or a check failed
EXIT_NO_VEHICLE = 2  # no (unique) vehicle on the link within --connect-timeout, or the link cannot be opened
EXIT_TIMEOUT = 3  # no answer, or the awaited state / condition did not come within --timeout
EXIT_LINK_LOST = 4  # the vehicle stopped sending heartbeats, or the link broke, during the command
EXIT_FILE = 5  # a file could not be read, parsed or written (mission, params, log, plot)
EXIT_USAGE = 64  # bad command line (EX_USAGE)
EXIT_INTERRUPTED = 130  # Ctrl-C

NAN = math.nan


class GcsError(Exception):
    def __init__(self, code: int, message: str, **details):
        super().__init__(message)
        self.code = code
        self.details = details


# -- output ------------------------------------------------------------------------
class Output:
    def __init__(self, json_mode: bool, quiet: bool = False, stream=None, err=None):
        self.json = json_mode
        self.quiet = quiet
        self.stream = stream or sys.stdout
        self.err = err or sys.stderr
        self._progress_open = False
        self.last_warning = ""

    def line(self, text: str = "") -> None:
        if not self.json:
            self.stream.write(text + "\n")
            self.stream.flush()

    def lines(self, lines) -> None:
        for ln in lines:
            self.line(ln)

    def warn(self, text: str) -> None:
        self.last_warning = text
        self.end_progress()
        self.err.write(f"gcs: {text}\n")
        self.err.flush()

    def progress(self, label: str, done: int, total: int | None) -> None:
        """A progress bar on stderr when it is a terminal (scripts see nothing)."""
        if self.quiet or not _isatty(self.err):
            return
        if total:
            frac = min(1.0, done / total)
            bar = "#" * int(frac * 30)
            self.err.write(f"\r{label} [{bar:<30}] {done}/{total}")
        else:
            self.err.write(f"\r{label} {done}")
        self.err.flush()
        self._progress_open = True
        if total and done >= total:
            self.end_progress()

    def end_progress(self) -> None:
        if self._progress_open:
            self.err.write("\n")
            self.err.flush()
            self._progress_open = False

    def document(self, doc: dict) -> None:
        import json

        self.stream.write(json.dumps(doc, default=_json_default, allow_nan=False, sort_keys=False) + "\n")
        self.stream.flush()


def _isatty(f) -> bool:
    try:
        return f.isatty()
    except (AttributeError, ValueError):
        return False


def _json_default(o):
    if hasattr(o, "to_dict"):
        return o.to_dict()
    if isinstance(o, (set, tuple)):
        return list(o)
    return str(o)


def _clean(obj):
    """NaN/inf -> None, recursively (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


# -- the session: an open link to one vehicle ----------------------------------------------
class Session:
    def __init__(self, link: Link, out: Output, args):
        self.link = link
        self.out = out
        self.args = args
        retries = getattr(args, "retries", None)
        self.cmd = CommandClient(link) if retries is None else CommandClient(link, retries=retries)
        self._params: ParamClient | None = None
        self.missions = MissionClient(link) if retries is None else MissionClient(link, retries=retries)
        self._caps: int | None = None
        self._version = None

    @property
    def sysid(self) -> int:
        return self.link.target

    def snap(self) -> dict:
        return self.link.snapshot()

    def autopilot_version(self):
        if self._version is None:
            m = self.cmd.fetch_message("AUTOPILOT_VERSION", mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 1.5)
            if m is None:  # older autopilots: MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES
                with self.link.subscribe({"AUTOPILOT_VERSION"}, self.sysid) as sub:
                    CommandClient(self.link, per_try_s=0.5, retries=1).long(
                        mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1.0)
                    m = sub.get(0.5)
            self._version = m if m is not None else False
        return self._version or None

    def capabilities(self) -> int | None:
        v = self.autopilot_version()
        return v.capabilities if v is not None else None

    @property
    def params(self) -> ParamClient:
        if self._params is None:
            caps = self.capabilities()
            if caps is not None:
                bytewise = bool(caps & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE)
            else:
                bytewise = self.snap().get("autopilot") == "PX4"
            retries = getattr(self.args, "retries", None)
            self._params = ParamClient(self.link, bytewise=bytewise) if retries is None else \
                ParamClient(self.link, bytewise=bytewise, retries=retries)
        return self._params

    def request(self, *msg_ids: int) -> None:
        """Ask for messages without waiting for the ACKs (their answers update the state)."""
        v = self.link.vehicle
        for mid in msg_ids:
            self.link.send(mavlink.MAVLink_command_long_message(v.sysid, v.compid, mavlink.MAV_CMD_REQUEST_MESSAGE,
                                                                0, float(mid), NAN, NAN, NAN, NAN, NAN, 0.0))

    def wait_snap(self, pred, timeout: float):
        """The first snapshot for which pred(snapshot) holds, or None after `timeout`."""
        box = []

        def check():
            s = self.link.vehicle.snapshot(time.monotonic())
            if pred(s):
                box.append(s)
                return True
            return False

        return box[0] if self.link.wait_for(check, timeout, min_interval_s=0.02) else None

    def home(self, timeout: float = 3.0) -> tuple:
        v = self.link.vehicle
        if v.home is None:
            self.request(mavlink.MAVLINK_MSG_ID_HOME_POSITION)
            if not self.link.wait_for(lambda: v.home is not None, timeout):
                raise GcsError(EXIT_TIMEOUT, "the vehicle has no home position (no HOME_POSITION received)")
        return v.home


def _session_key(a):
    try:
        return keyfile.session_key(getattr(a, "signing_key", None), getattr(a, "no_signing", False))[0]
    except keyfile.SigningKeyError as e:
        raise GcsError(EXIT_FILE, str(e)) from None


def open_session(a, out: Output) -> Session:
    tlog = None
    if not a.no_tlog:
        tlog = a.tlog or logs.new_log_path(a.log_dir, a.command)
    key = _session_key(a)
    try:
        link = Link(a.connect, baud=a.baud, tlog_path=tlog, signing_key=key)
    except (LinkError, OSError) as e:
        raise GcsError(EXIT_NO_VEHICLE, str(e)) from None
    try:
        link.wait_vehicle(a.sysid, a.connect_timeout)
    except NoVehicle as e:
        link.close()
        msg = str(e)
        if link.mav.signing.reject_count:
            msg += (f" ({link.mav.signing.reject_count} frames arrived with signatures that did not check: "
                    "a different signing key?)")
        raise GcsError(EXIT_NO_VEHICLE, msg, vehicles=e.vehicles) from None
    except BaseException:
        link.close()
        raise
    return Session(link, out, a)


# -- command helpers -------------------------------------------------------------------------
def _refused(what: str, res) -> GcsError:
    if res.result is None:
        return GcsError(EXIT_TIMEOUT, f"{what}: no answer from the vehicle after {res.attempts} attempts",
                        **res.to_dict())
    msg = f"{what} refused: {res.result_name}"
    if res.reason:
        msg += f": {res.reason}"
    return GcsError(EXIT_REFUSED, msg, **res.to_dict())


def _expect_ok(what: str, res) -> None:
    if res.result != ACCEPTED:
        raise _refused(what, res)


def _await(s: Session, pred, timeout: float, what: str):
    snap = s.wait_snap(pred, timeout)
    if snap is None:
        cur = s.snap()
        raise GcsError(EXIT_TIMEOUT, f"{what} not reached within {timeout:g} s "
                       f"(mode {cur.get('mode')}, {dashboard.armed_word(cur)}, alt {cur.get('alt')})",
                       state=_brief(cur))
    return snap


def _brief(snap: dict) -> dict:
    keys = ("mode", "armed", "landed_state", "alt", "alt_amsl", "lat", "lon", "groundspeed", "battery_pct",
            "mission_seq", "mission_total", "mission_state")
    return {k: snap.get(k) for k in keys if k in snap}


def _set_mode(s: Session, name: str, timeout: float) -> dict:
    name = modes.normalize(name)
    armed = bool(s.snap().get("armed"))
    p1, p2, p3 = modes.set_mode_params(name, armed)
    res = s.cmd.long(mavlink.MAV_CMD_DO_SET_MODE, p1, p2, p3)
    _expect_ok(f"mode {name}", res)
    snap = _await(s, lambda sn: modes.same_mode(sn.get("mode", ""), name), timeout, f"mode {name}")
    s.out.line(f"mode {name}")
    return {"mode": snap.get("mode"), "ack": res.to_dict()}
