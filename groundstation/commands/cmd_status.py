"""`gcs status`, `watch`, `link`, `wait`, `vehicles`: reading the vehicle and the link."""

from __future__ import annotations

import time

from pymavlink.dialects.v20 import common as mavlink

from ..files import logs
from ..link.connection import Link
from ..link.errors import LinkError
from ..protocols import conditions
from ..session import (EXIT_NO_VEHICLE, EXIT_TIMEOUT, EXIT_USAGE, GcsError, Output, Session, _brief, _clean,
                      _isatty, _session_key)
from . import dashboard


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


def cmd_link(s: Session, a) -> dict:
    link = s.link
    v = link.vehicle
    with link.cond:
        tr = link.seq.get((v.sysid, v.compid))
        r0, l0 = (tr.received, tr.lost) if tr else (0, 0)
        bytes0 = link.rx_bytes
        counts0 = dict(link.rates.totals)
    link.timesync_period_s = 0.25
    link.timesync_now()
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
