"""`gcs`: the command line. Argument parsing, one handler per command, exit codes, --json output.

Every handler takes a Session (the open link and the protocol clients) and the parsed
arguments, prints its human-readable text through `s.out`, and returns the JSON
document of its result; failures raise GcsError with an exit code. `gcs shell` runs
the same handlers on the same parser, one line at a time (see shell.py).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

from iolib.files import atomic_write

from . import conditions, dashboard, logs, modes, paramfile, planfile, signing
from .commands import ACCEPTED, CommandClient
from .link import Link, LinkError, NoVehicle, VehicleLost, mavlink, signing_timestamp_now
from .mission import MissionClient, MissionError
from .params import ParamClient, ParamError

# Exit codes (documented in groundstation/README.md).
EXIT_OK = 0
EXIT_REFUSED = 1  # the vehicle refused (MAV_RESULT / MAV_MISSION_RESULT / param echo) or a check failed
EXIT_NO_VEHICLE = 2  # no (unique) vehicle on the link within --connect-timeout, or the link cannot be opened
EXIT_TIMEOUT = 3  # no answer, or the awaited state / condition did not come within --timeout
EXIT_LINK_LOST = 4  # the vehicle stopped sending heartbeats, or the link broke, during the command
EXIT_FILE = 5  # a file could not be read, parsed or written (mission, params, log, plot)
EXIT_USAGE = 64  # bad command line (EX_USAGE)
EXIT_INTERRUPTED = 130  # Ctrl-C

DEFAULT_URL = "udpin:0.0.0.0:14550"
NAN = math.nan


class GcsError(Exception):
    def __init__(self, code: int, message: str, **details):
        super().__init__(message)
        self.code = code
        self.details = details


class UsageError(Exception):
    pass


class Parser(argparse.ArgumentParser):
    """argparse that raises instead of exiting with status 2 (2 means 'no vehicle' here)."""

    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")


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
        return signing.session_key(getattr(a, "signing_key", None), getattr(a, "no_signing", False))[0]
    except signing.SigningKeyError as e:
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


# -- handlers ------------------------------------------------------------------------------------
def cmd_status(s: Session, a) -> dict:
    s.request(mavlink.MAVLINK_MSG_ID_HOME_POSITION, mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
              mavlink.MAVLINK_MSG_ID_SYS_STATUS, mavlink.MAVLINK_MSG_ID_GPS_RAW_INT,
              mavlink.MAVLINK_MSG_ID_BATTERY_STATUS)
    v = s.link.vehicle
    want = ("HEARTBEAT", "SYS_STATUS", "GLOBAL_POSITION_INT", "ATTITUDE", "GPS_RAW_INT", "EXTENDED_SYS_STATE")
    s.link.wait_for(lambda: all(k in v.msgs for k in want) and s.link.rtt.last_s is not None, a.timeout)
    snap = s.snap()
    link = s.link.link_snapshot()
    with s.link.cond:
        texts = list(v.texts)[-5:]
    s.out.lines(dashboard.status_lines(snap, link, texts, title=f"Vehicle {s.sysid} on {s.link.url}"))
    return {"vehicle": _clean(snap), "link": _clean(_link_brief(link)),
            "statustexts": [{"severity": t.severity_name, "text": t.text} for t in texts]}


def _link_brief(link: dict) -> dict:
    return {k: link.get(k) for k in ("url", "rtt_ms", "loss_pct", "seq_stuck", "heartbeat_age_s", "vehicle_clock_rate")}


def cmd_watch(s: Session, a) -> dict:
    tty = _isatty(s.out.stream) and not s.out.json
    frames = 0
    t_end = time.monotonic() + a.duration if a.duration else None
    v = s.link.vehicle
    try:
        while True:
            snap = s.snap()
            link = s.link.link_snapshot()
            if s.out.json:
                s.out.document(_clean({"ok": True, "command": "watch", "frame": frames, "vehicle": snap,
                                       "link": _link_brief(link)}))
            else:
                with s.link.cond:
                    texts = list(v.texts)[-a.texts:]
                lines = dashboard.status_lines(snap, link, texts,
                                               title=f"Vehicle {s.sysid} on {s.link.url}   {time.strftime('%H:%M:%S')}")
                if tty:  # home, each line cleared to its end, then the rest of the screen: no flicker
                    if frames == 0:
                        s.out.stream.write("\033[2J")
                    s.out.stream.write("\033[H" + "".join(ln + "\033[K\n" for ln in lines) + "\033[J")
                    s.out.stream.flush()
                else:
                    s.out.lines(lines + ["---"])
            frames += 1
            if a.count and frames >= a.count:
                break
            if t_end is not None and time.monotonic() >= t_end:
                break
            s.link.wait_for(lambda: False, a.interval)  # sleeps on the condition; raises if the vehicle is lost
    except KeyboardInterrupt:
        pass
    return {"frames": frames, "_no_document": s.out.json}


def cmd_arm(s: Session, a) -> dict:
    force = 21196.0 if a.force else 0.0
    res = s.cmd.long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, force)
    _expect_ok("arm", res)
    _await(s, lambda sn: sn.get("armed") is True, a.timeout, "armed state")
    s.out.line("armed")
    return {"armed": True, "ack": res.to_dict()}


def cmd_disarm(s: Session, a) -> dict:
    res = s.cmd.long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, 21196.0 if a.force else 0.0)
    _expect_ok("disarm", res)
    _await(s, lambda sn: sn.get("armed") is False, a.timeout, "disarmed state")
    s.out.line("disarmed")
    return {"armed": False, "ack": res.to_dict()}


def cmd_takeoff(s: Session, a) -> dict:
    p7 = NAN
    target_rel = a.alt
    if a.alt is not None:
        home = s.home()
        p7 = home[2] + a.alt
    before = s.snap()
    res = s.cmd.long(mavlink.MAV_CMD_NAV_TAKEOFF, NAN, NAN, NAN, NAN, NAN, NAN, p7)
    _expect_ok("takeoff", res)
    if before.get("in_air"):
        s.out.line("takeoff accepted (already in the air)")
        return {"ack": res.to_dict(), "in_air": True}
    snap = _await(s, lambda sn: sn.get("mode") == "AUTO.TAKEOFF" or sn.get("landed_state") in ("TAKEOFF", "IN_AIR"),
                  a.timeout, "takeoff")
    doc = {"ack": res.to_dict(), "mode": snap.get("mode")}
    if a.wait:
        if target_rel is None:
            try:
                target_rel = float(s.params.read("MIS_TAKEOFF_ALT").value)
            except ParamError:
                target_rel = None
        tol = 0.5

        def done(sn):
            if sn.get("mode") == "AUTO.TAKEOFF" or sn.get("alt") is None:
                return False
            return target_rel is None or sn["alt"] >= target_rel - tol

        snap = _await(s, done, a.wait_timeout, f"takeoff altitude {target_rel} m")
        doc.update(mode=snap.get("mode"), alt=snap.get("alt"))
        s.out.line(f"took off: {snap.get('alt'):.1f} m above home, {snap.get('mode')}")
    else:
        s.out.line(f"taking off ({snap.get('mode')})" + (f" to {a.alt:g} m above home" if a.alt is not None else ""))
    return doc


def _landing_wait(s: Session, a, doc: dict) -> dict:
    if a.wait:
        snap = _await(s, lambda sn: sn.get("landed") is True and (sn.get("armed") is False or not a.disarmed),
                      a.wait_timeout, "landed" + (" and disarmed" if a.disarmed else ""))
        doc.update(landed=True, armed=snap.get("armed"))
        s.out.line("landed" + (", disarmed" if snap.get("armed") is False else ""))
    return doc


def cmd_land(s: Session, a) -> dict:
    res = s.cmd.long(mavlink.MAV_CMD_NAV_LAND)
    _expect_ok("land", res)
    snap = _await(s, lambda sn: (sn.get("mode") == "AUTO.LAND" or sn.get("landed_state") == "LANDING"
                                 or sn.get("landed")), a.timeout, "landing")
    s.out.line(f"landing ({snap.get('mode')})")
    return _landing_wait(s, a, {"ack": res.to_dict(), "mode": snap.get("mode")})


def cmd_rtl(s: Session, a) -> dict:
    res = s.cmd.long(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    if res.result == mavlink.MAV_RESULT_UNSUPPORTED:  # some autopilots only know the mode
        return _set_mode(s, "AUTO.RTL", a.timeout)
    _expect_ok("rtl", res)
    snap = _await(s, lambda sn: sn.get("mode") == "AUTO.RTL" or sn.get("landed"), a.timeout, "mode AUTO.RTL")
    s.out.line(f"returning to launch ({snap.get('mode')})")
    return _landing_wait(s, a, {"ack": res.to_dict(), "mode": snap.get("mode")})


def cmd_hold(s: Session, a) -> dict:
    return _set_mode(s, "AUTO.LOITER", a.timeout)


def cmd_mode(s: Session, a) -> dict:
    try:
        name = modes.normalize(a.name)
    except modes.UnknownMode as e:
        raise GcsError(EXIT_USAGE, str(e)) from None
    return _set_mode(s, name, a.timeout)


def cmd_goto(s: Session, a) -> dict:
    if a.ned is not None:
        n, e, d = a.ned
        home = s.home()
        lat, lon = _offset(home[0], home[1], n, e)
        alt, frame, alt_desc = -d, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, f"{-d:g} m above home"
    else:
        if a.coords is None or len(a.coords) != 3:
            raise GcsError(EXIT_USAGE, "goto needs LAT LON ALT, or --ned N E D")
        lat, lon, alt = a.coords
        if not (-90 <= lat <= 90 and -180 <= lon <= 180):
            raise GcsError(EXIT_USAGE, f"goto: {lat}, {lon} is not a latitude, longitude")
        frame = mavlink.MAV_FRAME_GLOBAL_INT if a.amsl else mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        alt_desc = f"{alt:g} m " + ("AMSL" if a.amsl else "above home")
    yaw = math.radians(a.yaw) if a.yaw is not None else NAN
    speed = a.speed if a.speed is not None else -1.0
    res = s.cmd.int(mavlink.MAV_CMD_DO_REPOSITION, frame, speed, float(mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE),
                    NAN, yaw, int(round(lat * 1e7)), int(round(lon * 1e7)), float(alt))
    _expect_ok("goto", res)
    amsl = frame == mavlink.MAV_FRAME_GLOBAL_INT
    doc = {"ack": res.to_dict(),
           "target": {"lat": lat, "lon": lon, "alt": alt, "alt_frame": "amsl" if amsl else "relative"}}
    if a.wait:
        def arrived(sn):
            if "lat" not in sn:
                return False
            from .state import distance_m

            dz = (sn["alt_amsl"] if frame == mavlink.MAV_FRAME_GLOBAL_INT else sn["alt"]) - alt
            return distance_m(sn["lat"], sn["lon"], lat, lon) <= a.radius and abs(dz) <= max(0.5, a.radius / 2)

        snap = _await(s, arrived, a.wait_timeout, f"position {lat:.7f}, {lon:.7f}")
        doc["arrived"] = True
        doc["position"] = {k: snap.get(k) for k in ("lat", "lon", "alt", "alt_amsl")}
        s.out.line(f"arrived at {lat:.7f}, {lon:.7f}, {alt_desc}")
    else:
        s.out.line(f"going to {lat:.7f}, {lon:.7f}, {alt_desc}")
    return doc


def _offset(lat, lon, n, e):
    from .state import offset_latlon

    return offset_latlon(lat, lon, n, e)


# -- mission ----------------------------------------------------------------------------------
def _mission_error(e: MissionError) -> GcsError:
    return GcsError(EXIT_TIMEOUT if e.timeout else EXIT_REFUSED, str(e), result=e.result_name, reason=e.reason)


def _load_plan(path: str) -> planfile.Mission:
    try:
        return planfile.load(path)
    except planfile.PlanError as e:
        raise GcsError(EXIT_FILE, str(e)) from None


def cmd_mission_upload(s: Session, a) -> dict:
    mission = _load_plan(a.file)
    t0 = time.monotonic()
    try:
        info = s.missions.upload(mission.items, progress=lambda d, n: s.out.progress("upload", d, n))
    except MissionError as e:
        raise _mission_error(e) from None
    finally:
        s.out.end_progress()
    elapsed = time.monotonic() - t0
    doc = {"file": a.file, "count": len(mission.items), "elapsed_s": round(elapsed, 3),
           "retries": info.get("retries", 0)}
    if a.verify:
        try:
            back = s.missions.download()
        except MissionError as e:
            raise _mission_error(e) from None
        same = planfile.Mission(back).same_items(mission)
        doc["verified"] = same
        if not same:
            raise GcsError(EXIT_REFUSED, "mission verify failed: the vehicle's mission differs from the file", **doc)
    s.out.line(f"uploaded {len(mission.items)} items from {a.file} in {elapsed:.2f} s"
               + (", verified" if a.verify else ""))
    return doc


def cmd_mission_download(s: Session, a) -> dict:
    v = s.link.vehicle
    if v.home is None:
        s.request(mavlink.MAVLINK_MSG_ID_HOME_POSITION)  # for the file's planned home; arrives meanwhile
    t0 = time.monotonic()
    try:
        items = s.missions.download(progress=lambda d, n: s.out.progress("download", d, n))
    except MissionError as e:
        raise _mission_error(e) from None
    finally:
        s.out.end_progress()
    elapsed = time.monotonic() - t0
    if a.file and v.home is None:
        s.link.wait_for(lambda: v.home is not None, 1.0)
    mission = planfile.Mission(items, v.home)
    doc = {"count": len(items), "elapsed_s": round(elapsed, 3),
           "items": [_clean(dict(seq=k, command=it.command, name=it.name, frame=it.frame,
                                 params=list(it.params), autocontinue=it.autocontinue))
                     for k, it in enumerate(items)]}
    if a.file:
        try:
            planfile.save(mission, a.file, a.format)
        except (OSError, planfile.PlanError) as e:
            raise GcsError(EXIT_FILE, f"cannot write {a.file}: {e}") from None
        doc["file"] = a.file
        s.out.line(f"downloaded {len(items)} items to {a.file} in {elapsed:.2f} s")
    else:
        s.out.line(f"{len(items)} items")
        for k, it in enumerate(items):
            s.out.line(f"  {k:3d} {it.name:<18} frame {it.frame:<2} "
                       f"p1..4 {_p(it.param1)} {_p(it.param2)} {_p(it.param3)} {_p(it.param4)}  "
                       f"x {_p(it.x, 7)} y {_p(it.y, 7)} z {_p(it.z, 2)}")
    return doc


def _p(v, nd: int = 2) -> str:
    return "nan" if v != v else f"{v:.{nd}f}"


def cmd_mission_clear(s: Session, a) -> dict:
    try:
        s.missions.clear()
    except MissionError as e:
        raise _mission_error(e) from None
    s.out.line("mission cleared")
    return {"cleared": True}


def cmd_mission_start(s: Session, a) -> dict:
    res = s.cmd.long(mavlink.MAV_CMD_MISSION_START, float(a.first or 0), NAN)
    if res.result == mavlink.MAV_RESULT_UNSUPPORTED:
        if a.first:
            s.missions.set_current(a.first)
        return _set_mode(s, "AUTO.MISSION", a.timeout)
    _expect_ok("mission start", res)
    snap = _await(s, lambda sn: sn.get("mode") == "AUTO.MISSION", a.timeout, "mode AUTO.MISSION")
    doc = {"ack": res.to_dict(), "mode": snap.get("mode")}
    if a.wait:
        snap = _await(s, lambda sn: sn.get("mission_done") or (sn.get("landed") and sn.get("armed") is False
                                                              and sn.get("mission_state") != "ACTIVE"),
                      a.wait_timeout, "mission complete")
        doc.update(mission_state=snap.get("mission_state"), mission_seq=snap.get("mission_seq"))
        s.out.line(f"mission {snap.get('mission_state', 'finished').lower()}")
    else:
        s.out.line("mission started")
    return doc


def cmd_mission_status(s: Session, a) -> dict:
    v = s.link.vehicle
    if "MISSION_CURRENT" not in v.msgs:
        s.request(mavlink.MAVLINK_MSG_ID_MISSION_CURRENT)
    if not s.link.wait_for(lambda: "MISSION_CURRENT" in v.msgs, a.timeout):
        raise GcsError(EXIT_TIMEOUT, "no MISSION_CURRENT from the vehicle")
    snap = s.snap()
    with s.link.cond:
        reached = list(v.reached)
    doc = {"seq": snap.get("mission_seq"), "total": snap.get("mission_total"), "state": snap.get("mission_state"),
           "done": snap.get("mission_done"), "mode": snap.get("mode"), "reached": reached}
    total = doc["total"] or 0
    s.out.line(f"mission: {'item %d of %d' % (doc['seq'], total) if total else 'no items'}, {doc['state']}"
               f" (mode {doc['mode']})")
    return doc


# -- params ---------------------------------------------------------------------------------------
def _param_error(e: ParamError) -> GcsError:
    return GcsError(EXIT_TIMEOUT if e.timeout else EXIT_REFUSED, str(e), reason=e.reason)


def _fetch_all(s: Session) -> dict:
    try:
        return s.params.fetch_all(progress=lambda d, n: s.out.progress("parameters", d, n))
    except ParamError as e:
        raise _param_error(e) from None
    finally:
        s.out.end_progress()


def cmd_param_list(s: Session, a) -> dict:
    t0 = time.monotonic()
    allp = _fetch_all(s)
    elapsed = time.monotonic() - t0
    sel = [p for p in allp.values() if paramfile.matches(p.name, a.pattern)]
    width = max((len(p.name) for p in sel), default=0)
    for p in sel:
        s.out.line(f"{p.name:<{width}}  {paramfile.format_value(p.value, p.ptype)}")
    if not s.out.json and a.pattern:
        s.out.line(f"({len(sel)} of {len(allp)} parameters)")
    return {"count": len(sel), "total": len(allp), "elapsed_s": round(elapsed, 3),
            "params": {p.name: _clean(p.value) for p in sel},
            "types": {p.name: p.type_name for p in sel}}


def cmd_param_get(s: Session, a) -> dict:
    out = {}
    for name in a.names:
        try:
            p = s.params.read(name)
        except ParamError as e:
            raise _param_error(e) from None
        out[p.name] = p
        s.out.line(f"{p.name} = {paramfile.format_value(p.value, p.ptype)}"
                   + (f" ({p.type_name})" if a.verbose else ""))
    return {"params": {n: _clean(p.value) for n, p in out.items()}, "types": {n: p.type_name for n, p in out.items()}}


def cmd_param_set(s: Session, a) -> dict:
    try:
        before = s.params.read(a.name)
        p = s.params.set(a.name, a.value, before.ptype)
    except ParamError as e:
        raise _param_error(e) from None
    except ValueError as e:
        raise GcsError(EXIT_USAGE, f"param set {a.name}: {e}") from None
    s.out.line(f"{p.name} = {paramfile.format_value(p.value, p.ptype)}"
               + (f" (was {paramfile.format_value(before.value, before.ptype)})" if before.value != p.value else ""))
    return {"name": p.name, "value": _clean(p.value), "previous": _clean(before.value), "type": p.type_name}


def cmd_param_save(s: Session, a) -> dict:
    allp = _fetch_all(s)
    sel = [p for p in allp.values() if paramfile.matches(p.name, a.pattern)]
    v = s.autopilot_version()
    header = "Stack: PX4" if s.snap().get("autopilot") == "PX4" else ""
    if v is not None:
        ver = v.flight_sw_version
        header += f"\nVersion: {ver >> 24 & 0xFF}.{ver >> 16 & 0xFF}.{ver >> 8 & 0xFF}"
    text = paramfile.write_qgc([paramfile.ParamEntry(p.name, p.value, p.ptype) for p in sel], s.sysid,
                               s.link.vehicle.compid, header.strip())
    try:
        atomic_write(a.file, text)
    except OSError as e:
        raise GcsError(EXIT_FILE, f"cannot write {a.file}: {e.strerror or e}") from None
    s.out.line(f"saved {len(sel)} parameters to {a.file}")
    return {"file": a.file, "count": len(sel)}


def _load_params_file(path: str):
    try:
        return paramfile.load(path)
    except paramfile.ParamFileError as e:
        raise GcsError(EXIT_FILE, str(e)) from None


def cmd_param_load(s: Session, a) -> dict:
    entries = _load_params_file(a.file)
    allp = _fetch_all(s)
    changed, unchanged, failed = [], 0, []
    for e in entries:
        cur = allp.get(e.name)
        if cur is None:
            failed.append({"name": e.name, "error": "not on the vehicle"})
            s.out.warn(f"{e.name}: not on the vehicle, skipped")
            continue
        try:
            v = paramfile.coerce(e.value, cur.ptype)
        except ValueError as err:
            failed.append({"name": e.name, "error": str(err)})
            s.out.warn(f"{e.name}: {err}")
            continue
        if paramfile.same_value(cur.value, v, cur.ptype):
            unchanged += 1
            continue
        try:
            p = s.params.set(e.name, v, cur.ptype)
        except ParamError as err:
            if err.timeout:
                raise _param_error(err) from None
            failed.append({"name": e.name, "error": str(err)})
            s.out.warn(str(err))
            continue
        changed.append({"name": p.name, "value": _clean(p.value), "previous": _clean(cur.value)})
        s.out.line(f"{p.name} = {paramfile.format_value(p.value, p.ptype)} "
                   f"(was {paramfile.format_value(cur.value, cur.ptype)})")
    s.out.line(f"{len(changed)} changed, {unchanged} already equal, {len(failed)} failed")
    doc = {"file": a.file, "changed": changed, "unchanged": unchanged, "failed": failed}
    if failed:
        raise GcsError(EXIT_REFUSED, f"{len(failed)} of {len(entries)} parameters not set", **doc)
    return doc


def cmd_param_diff(s: Session, a) -> dict:
    entries = _load_params_file(a.file)
    allp = _fetch_all(s)
    diffs = paramfile.diff({n: (p.value, p.ptype) for n, p in allp.items()}, entries)
    for d in diffs:
        ptype = allp[d["name"]].ptype if d["name"] in allp else paramfile.MAV_PARAM_TYPE_REAL32
        vv = "-" if d["vehicle"] is None else paramfile.format_value(d["vehicle"], ptype)
        s.out.line(f"{d['name']:<16}  vehicle {vv:>12}  file {d['file']!s:>12}"
                   + (f"  ({d['note']})" if d.get("note") else ""))
    s.out.line(f"{len(diffs)} of {len(entries)} parameters differ from {a.file}")
    doc = {"file": a.file, "compared": len(entries), "differences": _clean(diffs)}
    if diffs:
        doc["_exit"] = EXIT_REFUSED
    return doc


# -- link, wait, log, plot, vehicles ----------------------------------------------------------------
def cmd_link(s: Session, a) -> dict:
    link = s.link
    v = link.vehicle
    with link.cond:
        tr = link.seq.get((v.sysid, v.compid))
        r0, l0 = (tr.received, tr.lost) if tr else (0, 0)
        bytes0 = link.rx_bytes
        counts0 = dict(link.rates.totals)
    link.timesync_period_s = 0.25
    link._next_ts = 0.0
    link.wake()
    t0 = time.monotonic()
    try:
        link.wait_for(lambda: False, a.duration)
    finally:
        link.timesync_period_s = 1.0
    dur = time.monotonic() - t0
    snap = link.link_snapshot()
    with link.cond:
        tr = link.seq.get((v.sysid, v.compid))
        counts = {k: n - counts0.get(k, 0) for k, n in link.rates.totals.items()}
        rx_bytes = link.rx_bytes - bytes0
    received = (tr.received - r0) if tr else 0
    lost = (tr.lost - l0) if tr else 0
    if tr is None or tr.stuck:
        loss = None
    else:
        loss = 100.0 * lost / (received + lost) if received + lost else 0.0
    snap.update(duration_s=dur, received=received, lost=lost, loss_pct=loss,
                rates_hz={k: round(n / dur, 2) for k, n in sorted(counts.items()) if n > 0},
                rx_bytes_per_s=rx_bytes / dur)
    s.out.lines(dashboard.link_lines(snap))
    return _clean(snap)


def cmd_wait(s: Session, a) -> dict:
    try:
        conds = conditions.parse_all(a.conditions)
    except conditions.ConditionError as e:
        raise GcsError(EXIT_USAGE, str(e)) from None
    t0 = time.monotonic()
    snap = s.wait_snap(lambda sn: conditions.all_hold(conds, sn), a.timeout)
    if snap is None:
        cur = s.snap()
        pending = [c.describe(cur) for c in conds if not c.evaluate(cur)]
        raise GcsError(EXIT_TIMEOUT, f"timed out after {a.timeout:g} s waiting for: {'; '.join(pending)}",
                       state=_clean(_brief(cur)), pending=pending)
    elapsed = time.monotonic() - t0
    s.out.line(f"ok after {elapsed:.2f} s: " + ", ".join(c.describe(snap) for c in conds))
    return {"conditions": [c.text for c in conds], "elapsed_s": round(elapsed, 3), "state": _clean(_brief(snap))}


def cmd_vehicles(s: Session | None, a) -> dict:
    if s is not None:  # in the shell: the link we have
        s.link.wait_for(lambda: False, a.listen, check_alive=False)
        found = s.link.describe_vehicles()
        out = s.out
    else:
        tlog = None if a.no_tlog else (a.tlog or logs.new_log_path(a.log_dir, "vehicles"))
        try:
            link = Link(a.connect, baud=a.baud, tlog_path=tlog, signing_key=_session_key(a))
        except (LinkError, OSError) as e:
            raise GcsError(EXIT_NO_VEHICLE, str(e)) from None
        try:
            link.wait_for(lambda: bool(link.vehicles), a.connect_timeout, check_alive=False)
            link.wait_for(lambda: False, a.listen, check_alive=False)
            found = link.describe_vehicles()
        finally:
            link.close()
        out = Output(a.json)
    for v in found:
        out.line(f"sysid {v['sysid']:3d}  compid {v.get('compid')}  {v.get('autopilot')} {v.get('vehicle_type')}  "
                 f"{v.get('mode')}  {'ARMED' if v.get('armed') else 'disarmed'}")
    if not found:
        raise GcsError(EXIT_NO_VEHICLE, f"no vehicle heard on {a.connect} within {a.connect_timeout:g} s")
    return {"vehicles": found}


def cmd_log(s: Session | None, a) -> dict:
    out = s.out if s is not None else Output(a.json)
    d = a.log_dir or logs.default_log_dir()
    action = a.action or "list"
    entries = logs.list_logs(d)
    if action == "list":
        for e in entries:
            out.line(f"{time.strftime('%Y-%m-%d %H:%M:%S', time.localtime(e['mtime']))}  {e['bytes']:>10}  {e['path']}")
        if not entries:
            out.line(f"no logs in {d}")
        return {"directory": d, "logs": entries}
    if action == "last":
        if not entries:
            raise GcsError(EXIT_FILE, f"no logs in {d}")
        out.line(entries[-1]["path"])
        return {"path": entries[-1]["path"]}
    # info
    path = a.file or (entries[-1]["path"] if entries else None)
    if path is None:
        raise GcsError(EXIT_FILE, f"no logs in {d}")
    try:
        inf = logs.info(path)
    except logs.LogError as e:
        raise GcsError(EXIT_FILE, str(e)) from None
    out.line(f"{inf['path']}: {inf['messages']} messages, {inf['duration_s']:.1f} s, {inf['bytes']} bytes")
    for name, n in sorted(inf["counts"].items(), key=lambda kv: -kv[1]):
        out.line(f"  {name:<28} {n}")
    return inf


def cmd_plot(s: Session | None, a) -> dict:
    out = s.out if s is not None else Output(a.json)
    try:
        res = logs.plot(a.log, a.fields, a.output, a.plot_sysid)
    except logs.LogError as e:
        raise GcsError(EXIT_FILE, str(e)) from None
    except OSError as e:
        raise GcsError(EXIT_FILE, f"plot: {e}") from None
    out.line(f"wrote {res['output']} ({', '.join(f'{k}: {n} points' for k, n in res['fields'].items())})")
    return res


# -- signing ------------------------------------------------------------------------------------
def _new_key(a) -> bytes:
    if getattr(a, "passphrase", None):
        return signing.key_from_passphrase(a.passphrase)
    if getattr(a, "key", None):
        try:
            return signing.key_from_text(a.key)
        except signing.SigningKeyError as e:
            raise GcsError(EXIT_FILE, str(e)) from None
    return os.urandom(signing.KEY_LEN)


def _key_path(a) -> str:
    return getattr(a, "key_file", None) or signing.default_key_file()


def cmd_signing_setup(s: Session, a) -> dict:
    """SETUP_SIGNING with a new key; success = frames from the vehicle signed with it."""
    link = s.link
    key = _new_key(a)
    v = link.vehicle
    ts = signing_timestamp_now()
    t0 = time.monotonic()
    # Packed once with what we sign with now (an old key, or nothing): a repeat is the same frame. We keep
    # our old key until a frame signed with the new one arrives, so the vehicle's refusal can still be read.
    frame = link.send_packed(mavlink.MAVLink_setup_signing_message(v.sysid, v.compid, list(key), ts))
    link.start_probe(key)
    ok = False
    try:
        for attempt in range(a.tries):
            if attempt:
                link.send_bytes(frame)
            ok = link.wait_for(lambda: link.probe_ok, a.timeout / a.tries)
            if ok:
                break
    finally:
        link.start_probe(None)
    if ok:
        link.set_signing(key)
    else:
        texts = [t for t in _recent_texts(s) if "SETUP_SIGNING" in t or "signing" in t.lower()]
        why = texts[-1] if texts else ("no answer; SETUP_SIGNING is accepted only on a trusted link: serial, "
                                       "or an fcu link spec with 'trusted'")
        raise GcsError(EXIT_REFUSED, f"the vehicle did not start signing with the new key: {why}",
                       reason=texts[-1] if texts else None, statustexts=texts)
    path = None
    if not a.no_save:
        path = _key_path(a)
        try:
            signing.write_key_file(path, key)
        except OSError as e:
            raise GcsError(EXIT_FILE, f"signing is on, but the key could not be saved to {path}: {e}") from None
    fp = signing.fingerprint(key)
    s.out.line(f"signing on: key {fp}" + (f", saved to {path}" if path else " (not saved: --no-save)")
               + f" ({time.monotonic() - t0:.2f} s)")
    if a.show:
        s.out.line(key.hex())
    doc = {"signing": True, "fingerprint": fp, "key_file": path}
    if a.show:
        doc["key"] = key.hex()
    return doc


def _recent_texts(s: Session) -> list:
    with s.link.cond:
        return [t.text for t in s.link.vehicle.texts]


def cmd_signing_disable(s: Session, a) -> dict:
    """SETUP_SIGNING with an all-zero key and timestamp 0 (signed with our key); success = unsigned frames."""
    link = s.link
    if link.signing_key is None:
        raise GcsError(EXIT_USAGE, "no signing key in this session (the vehicle would refuse an unsigned request); "
                                   "give --signing-key or set one with `gcs signing key`")
    v = link.vehicle
    frame = link.send_packed(mavlink.MAVLink_setup_signing_message(v.sysid, v.compid, [0] * 32, 0))
    with link.cond:
        mark = link.unsigned_from_vehicle
    ok = False
    for attempt in range(a.tries):
        if attempt:
            link.send_bytes(frame)
        ok = link.wait_for(lambda: link.unsigned_from_vehicle > mark, a.timeout / a.tries)
        if ok:
            break
    if not ok:
        texts = [t for t in _recent_texts(s) if "SETUP_SIGNING" in t or "signing" in t.lower()]
        why = texts[-1] if texts else "no answer; SETUP_SIGNING is accepted only on a trusted link"
        raise GcsError(EXIT_REFUSED, f"the vehicle kept signing: {why}", reason=texts[-1] if texts else None,
                       statustexts=texts)
    link.set_signing(None)
    removed = None
    if not a.keep_key:
        path = _key_path(a)
        if os.path.exists(path):
            os.unlink(path)
            removed = path
    s.out.line("signing off" + (f"; removed {removed}" if removed else ""))
    return {"signing": False, "removed_key_file": removed}


def cmd_signing_key(s: Session | None, a) -> dict:
    """The local key: show it, set it (KEY / --passphrase / --generate), or --clear it. No vehicle needed."""
    out = s.out if s is not None else Output(a.json)
    path = _key_path(a)
    if a.clear:
        existed = os.path.exists(path)
        if existed:
            os.unlink(path)
        out.line(f"removed {path}" if existed else f"no key file at {path}")
        return {"key_file": path, "removed": existed}
    if a.key or a.passphrase or a.generate:
        key = _new_key(a)
        try:
            signing.write_key_file(path, key)
        except OSError as e:
            raise GcsError(EXIT_FILE, f"cannot write {path}: {e}") from None
        if s is not None:
            s.link.set_signing(key)
        out.line(f"key {signing.fingerprint(key)} saved to {path}")
        if a.show:
            out.line(key.hex())
        return {"key_file": path, "fingerprint": signing.fingerprint(key), **({"key": key.hex()} if a.show else {})}
    try:
        key, source = signing.session_key(getattr(a, "signing_key", None), getattr(a, "no_signing", False))
    except signing.SigningKeyError as e:
        raise GcsError(EXIT_FILE, str(e)) from None
    if key is None:
        out.line(f"no signing key ({source}); key file: {path}")
    else:
        out.line(f"key {signing.fingerprint(key)} from {source}")
        if a.show:
            out.line(key.hex())
    doc = {"key_file": path, "source": source, "fingerprint": signing.fingerprint(key)}
    if a.show and key is not None:
        doc["key"] = key.hex()
    return doc


def cmd_shell(s: Session, a) -> dict:
    from .shell import Shell

    code = Shell(s, build_parser()).run()
    return {"_exit": code, "_no_document": True}


# -- the parser ---------------------------------------------------------------------------------
HANDLERS = {}
NO_VEHICLE = {"log", "plot", "vehicles"}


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
    p.add_argument("--baud", type=int, default=None, help="serial baud rate (default 57600, or :BAUD in the URL)")
    p.add_argument("--sysid", type=int, default=_env_int("GCS_SYSID"),
                   help="vehicle system id, when several share the link (or $GCS_SYSID)")
    p.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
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
    p.add_argument("--retries", type=int, default=None, metavar="N",
                   help="retransmissions per step for commands, parameters and missions (lossy links)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    c = [common]

    def tmo(parser, default):
        parser.add_argument("--timeout", type=float, default=default, metavar="S",
                            help=f"how long to wait for the vehicle's answer / state (default {default:g} s)")

    x = _add(sub, "status", cmd_status, c, "one-screen summary of the vehicle")
    tmo(x, 2.0)
    x = _add(sub, "watch", cmd_watch, c, "live dashboard, refreshed until Ctrl-C")
    x.add_argument("--interval", type=float, default=0.5, metavar="S", help="refresh period (default 0.5 s)")
    x.add_argument("--count", type=int, default=0, metavar="N", help="stop after N frames")
    x.add_argument("--duration", type=float, default=0.0, metavar="S", help="stop after S seconds")
    x.add_argument("--texts", type=int, default=5, metavar="N", help="status texts shown (default 5)")
    x = _add(sub, "arm", cmd_arm, c, "arm the motors")
    x.add_argument("--force", action="store_true", help="skip the pre-arm checks (PX4 magic 21196)")
    tmo(x, 5.0)
    x = _add(sub, "disarm", cmd_disarm, c, "disarm the motors")
    x.add_argument("--force", action="store_true", help="disarm even in the air (the vehicle falls)")
    tmo(x, 5.0)
    x = _add(sub, "takeoff", cmd_takeoff, c, "take off (AUTO.TAKEOFF) to ALT m above home (default MIS_TAKEOFF_ALT)")
    x.add_argument("alt", nargs="?", type=float, default=None, help="altitude above home, m")
    x.add_argument("--wait", action="store_true", help="wait until the takeoff altitude is reached")
    x.add_argument("--wait-timeout", type=float, default=60.0, metavar="S")
    tmo(x, 5.0)
    for name, fn, text in (("land", cmd_land, "land here (AUTO.LAND)"),
                           ("rtl", cmd_rtl, "return to launch (AUTO.RTL)")):
        x = _add(sub, name, fn, c, text)
        x.add_argument("--wait", action="store_true", help="wait until landed")
        x.add_argument("--disarmed", action="store_true", help="with --wait: also wait for the auto-disarm")
        x.add_argument("--wait-timeout", type=float, default=120.0, metavar="S")
        tmo(x, 5.0)
    x = _add(sub, "hold", cmd_hold, c, "hold position (AUTO.LOITER)")
    tmo(x, 5.0)
    x = _add(sub, "mode", cmd_mode, c, "set the flight mode (PX4 names: " + ", ".join(modes.COMMAND_MODES[:10]) + ")")
    x.add_argument("name", metavar="NAME", help="PX4 mode name or alias (HOLD, RTL, LAND, MISSION, POSITION...)")
    tmo(x, 5.0)
    x = _add(sub, "goto", cmd_goto, c, "fly to a position and hold there (DO_REPOSITION)")
    x.add_argument("coords", nargs="*", type=float, metavar="LAT LON ALT",
                   help="latitude, longitude (deg), altitude (m above home; --amsl for AMSL)")
    x.add_argument("--ned", nargs=3, type=float, metavar=("N", "E", "D"), default=None,
                   help="target in metres north, east, down of home instead")
    x.add_argument("--amsl", action="store_true", help="ALT is above mean sea level")
    x.add_argument("--yaw", type=float, default=None, metavar="DEG", help="heading at the target")
    x.add_argument("--speed", type=float, default=None, metavar="M/S", help="ground speed")
    x.add_argument("--wait", action="store_true", help="wait until arrived")
    x.add_argument("--radius", type=float, default=1.0, metavar="M", help="arrival radius for --wait (default 1 m)")
    x.add_argument("--wait-timeout", type=float, default=120.0, metavar="S")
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
    x.add_argument("--first", type=int, default=0, metavar="SEQ", help="start at item SEQ")
    x.add_argument("--wait", action="store_true", help="wait until the mission is complete")
    x.add_argument("--wait-timeout", type=float, default=600.0, metavar="S")
    tmo(x, 5.0)
    x = _add(msub, "status", cmd_mission_status, c, "current item, total, mission state")
    tmo(x, 3.0)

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

    x = _add(sub, "link", cmd_link, c, "link quality: message rates, packet loss, round-trip time")
    x.add_argument("--duration", type=float, default=3.0, metavar="S", help="measuring time (default 3 s)")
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
        x.add_argument("--tries", type=int, default=3, metavar="N", help="send SETUP_SIGNING up to N times")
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
    x.add_argument("--listen", type=float, default=1.5, metavar="S", help="listen this long (default 1.5 s)")
    x = _add(sub, "log", cmd_log, c, "session logs: list, last (path of the newest), info [FILE]")
    x.add_argument("action", nargs="?", choices=("list", "last", "info"), default="list")
    x.add_argument("file", nargs="?", metavar="FILE")
    x = _add(sub, "plot", cmd_plot, c,
             "plot fields of a .tlog to a PNG, e.g. ATTITUDE.roll GLOBAL_POSITION_INT.relative_alt")
    x.add_argument("log", metavar="LOG")
    x.add_argument("fields", nargs="+", metavar="FIELD", help="MESSAGE.field or MESSAGE.field[i]")
    x.add_argument("-o", "--output", default=None, metavar="PNG", help="output file (default LOG with .png)")
    x.add_argument("--from-sysid", dest="plot_sysid", type=int, default=None, metavar="N",
                   help="only messages from system N (default: all but the ground station's)")
    _add(sub, "shell", cmd_shell, c, "interactive shell: the same commands, history, completion, live status line")
    return p


def _env_int(name: str):
    v = os.environ.get(name)
    try:
        return int(v) if v else None
    except ValueError:
        return None


COMMAND_TREE = {
    "status": None, "watch": None, "arm": None, "disarm": None, "takeoff": None, "land": None, "rtl": None,
    "hold": None, "mode": None, "goto": None, "link": None, "wait": None, "vehicles": None,
    "log": ["list", "last", "info"],
    "plot": None, "shell": None,
    "mission": ["upload", "download", "clear", "start", "status"],
    "signing": ["setup", "key", "disable"],
    "param": ["list", "get", "set", "save", "load", "diff"],
}


def command_label(a) -> str:
    parts = [a.command]
    for k in ("mission_command", "param_command", "signing_command"):
        v = getattr(a, k, None)
        if v:
            parts.append(v)
    return " ".join(parts)


def run_parsed(a, session: Session | None, out: Output) -> int:
    """Run one parsed command; print its document / error; return the exit code."""
    label = command_label(a)
    try:
        if session is None and a.command not in NO_VEHICLE and not getattr(a, "no_vehicle", False):
            with _closing(open_session(a, out)) as s:
                doc = a.handler(s, a)
        else:
            if session is not None:
                session.out = out
            doc = a.handler(session, a)
        code = doc.pop("_exit", EXIT_OK) if isinstance(doc, dict) else EXIT_OK
        if out.json and not doc.pop("_no_document", False):
            out.document(_clean({"ok": code == EXIT_OK, "command": label, "exit_code": code, **doc}))
        return code
    except GcsError as e:
        return _report(out, label, e.code, str(e), e.details)
    except VehicleLost as e:
        return _report(out, label, EXIT_LINK_LOST, str(e), {})
    except LinkError as e:
        return _report(out, label, EXIT_LINK_LOST, str(e), {})
    except MissionError as e:
        g = _mission_error(e)
        return _report(out, label, g.code, str(g), g.details)
    except ParamError as e:
        g = _param_error(e)
        return _report(out, label, g.code, str(g), g.details)
    except (planfile.PlanError, paramfile.ParamFileError, logs.LogError) as e:
        return _report(out, label, EXIT_FILE, str(e), {})
    except modes.UnknownMode as e:
        return _report(out, label, EXIT_USAGE, str(e), {})
    finally:
        out.end_progress()


class _closing:
    def __init__(self, s: Session):
        self.s = s

    def __enter__(self):
        return self.s

    def __exit__(self, *exc):
        self.s.link.close()
        return False


def _report(out: Output, label: str, code: int, message: str, details: dict) -> int:
    if out.json:
        out.document(_clean({**details, "ok": False, "command": label, "exit_code": code, "error": message}))
    else:
        out.warn(f"{label}: {message}")
        vehicles = details.get("vehicles")
        if vehicles:
            for v in vehicles:
                out.err.write(f"  sysid {v.get('sysid')}: {v.get('autopilot') or '?'} {v.get('vehicle_type') or ''} "
                              f"{v.get('mode') or ''}\n")
    return code


def main(argv=None) -> int:
    parser = build_parser()
    try:
        a = parser.parse_args(argv)
    except UsageError as e:
        sys.stderr.write(str(e) + "\n(try gcs --help, or gcs COMMAND --help)\n")
        return EXIT_USAGE
    except SystemExit as e:  # --help
        return int(e.code or 0)
    out = Output(a.json, a.quiet)
    try:
        return run_parsed(a, None, out)
    except KeyboardInterrupt:
        out.end_progress()
        sys.stderr.write("gcs: interrupted\n")
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
