"""`gcs log` and `gcs plot`: the session logs (no vehicle needed)."""

from __future__ import annotations

import time

from ..files import logs
from ..session import EXIT_FILE, GcsError, Output, Session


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
