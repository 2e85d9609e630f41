"""Session logs (.tlog) and plots: where logs go, listing them, summarising one, plotting fields.

A .tlog is pymavlink's telemetry log: per frame an 8-byte big-endian unix time in
microseconds, then the raw MAVLink frame. `gcs` writes one per session (everything
received and sent); mavlogdump.py, MAVExplorer and QGroundControl read it.
"""

from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"

import re
import time
from dataclasses import dataclass

_FIELD_RE = re.compile(r"^(?P<msg>[A-Z0-9_]+)\.(?P<field>[A-Za-z0-9_]+)(?:\[(?P<index>\d+)\])?$")


class LogError(ValueError):
    pass


def default_log_dir() -> str:
    env = os.environ.get("GCS_LOG_DIR")
    if env:
        return env
    state = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    return os.path.join(state, "gcs", "logs")


def new_log_path(directory: str | None = None, label: str = "") -> str:
    d = directory or default_log_dir()
    stamp = time.strftime("%Y%m%d-%H%M%S")
    tag = re.sub(r"[^A-Za-z0-9_.-]", "", label)[:20]
    name = f"{stamp}-{os.getpid()}" + (f"-{tag}" if tag else "") + ".tlog"
    return os.path.join(d, name)


def list_logs(directory: str | None = None) -> list[dict]:
    d = directory or default_log_dir()
    try:
        names = [n for n in os.listdir(d) if n.endswith(".tlog")]
    except FileNotFoundError:
        return []
    out = []
    for n in names:
        p = os.path.join(d, n)
        try:
            st = os.stat(p)
        except OSError:
            continue
        out.append({"path": p, "bytes": st.st_size, "mtime": st.st_mtime})
    out.sort(key=lambda e: (e["mtime"], e["path"]))
    return out


def _messages(path: str, types=None):
    """The messages of a tlog, by pymavlink's reader. Whatever that reader trips over in a file that
    is not a tlog (it raises more than one kind of error on garbage) is a LogError naming the file;
    frames of unknown ids (garbage that looks like a frame) are skipped, as are BAD_DATA."""
    from pymavlink import mavutil

    if not os.path.isfile(path):
        raise LogError(f"no such log: {path}" if not os.path.exists(path) else f"{path}: not a file")
    try:
        mlog = mavutil.mavlink_connection(path)
        while True:
            m = mlog.recv_match(type=types)
            if m is None:
                return
            if m.get_type() != "BAD_DATA" and not m.get_type().startswith("UNKNOWN_"):
                yield m
    except OSError as e:
        raise LogError(f"cannot read {path}: {e.strerror or e}") from None
    except Exception as e:  # noqa: BLE001 - pymavlink's reader on a file that is not a tlog
        raise LogError(f"{path}: not a tlog (pymavlink's reader cannot parse it: {type(e).__name__})") from None


def info(path: str) -> dict:
    """Message counts and time span of a tlog (by source system)."""
    counts: dict = {}
    sources: dict = {}
    first = last = None
    n = 0
    for m in _messages(path):
        t = m.get_type()
        n += 1
        counts[t] = counts.get(t, 0) + 1
        src = f"{m.get_srcSystem()}/{m.get_srcComponent()}"
        sources[src] = sources.get(src, 0) + 1
        ts = getattr(m, "_timestamp", None)
        if ts is not None:
            first = ts if first is None else first
            last = ts
    size = os.path.getsize(path)
    if n == 0 and size > 0:
        raise LogError(f"{path}: not a tlog (no MAVLink frame in its {size} bytes)")
    return {"path": path, "bytes": size, "messages": n, "duration_s": (last - first) if n else 0.0,
            "start_unix": first, "counts": dict(sorted(counts.items())), "sources": sources}


@dataclass(frozen=True)
class FieldSpec:
    text: str
    msg: str
    field: str
    index: int | None


def parse_field(text: str) -> FieldSpec:
    m = _FIELD_RE.match(text.strip())
    if not m:
        raise LogError(f"field {text!r}: expected MESSAGE.field or MESSAGE.field[i], e.g. ATTITUDE.roll")
    idx = m.group("index")
    return FieldSpec(text.strip(), m.group("msg"), m.group("field"), int(idx) if idx is not None else None)


def read_series(path: str, fields, sysid: int | None = None, exclude_sysid: int | None = 255) -> dict:
    """{field text: (times s from log start, values)} for the given FieldSpecs."""
    types = {f.msg for f in fields}
    series = {f.text: ([], []) for f in fields}
    t0 = None
    seen_types = set()
    for m in _messages(path, list(types)):
        src = m.get_srcSystem()
        if sysid is not None and src != sysid:
            continue
        if sysid is None and exclude_sysid is not None and src == exclude_sysid:
            continue
        t = m._timestamp
        if t0 is None:
            t0 = t
        mt = m.get_type()
        seen_types.add(mt)
        for f in fields:
            if f.msg != mt:
                continue
            if not hasattr(m, f.field):
                raise LogError(f"{f.text}: {mt} has no field {f.field!r} "
                               f"(fields: {', '.join(m.get_fieldnames())})")
            v = getattr(m, f.field)
            if f.index is not None:
                try:
                    v = v[f.index]
                except (TypeError, IndexError):
                    raise LogError(f"{f.text}: {mt}.{f.field} has no element {f.index}") from None
            if isinstance(v, (list, tuple, bytes, str)):
                raise LogError(f"{f.text}: {mt}.{f.field} is not a number (use [i] for arrays)")
            series[f.text][0].append(t - t0)
            series[f.text][1].append(float(v))
    for f in fields:
        if not series[f.text][0]:
            where = "" if f.msg in seen_types else f" (no {f.msg} messages in the log)"
            raise LogError(f"no data for {f.text} in {path}{where}")
    return series


def plot(path: str, field_texts, out: str | None = None, sysid: int | None = None, title: str | None = None) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fields = [parse_field(t) for t in field_texts]
    series = read_series(path, fields, sysid)
    out = out or os.path.splitext(path)[0] + ".png"
    n = len(fields)
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(10, 2.2 + 1.8 * n), squeeze=False)
    for ax, f in zip(axes[:, 0], fields):
        t, v = series[f.text]
        ax.plot(t, v, linewidth=1.0)
        ax.set_ylabel(f.text, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time since log start (s)")
    fig.suptitle(title or os.path.basename(path), fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return {"output": out, "fields": {f.text: len(series[f.text][0]) for f in fields}}
