"""The logger: one ULog per armed flight in the state folder's log directory (PX4's logger module).

Runs as the `ulog` shell task (fcu/tasks.py). SDLOG_MODE as PX4: 0 from arming until
disarming (default), 1 from boot until the first disarm (then as 0), 2 from boot until
shutdown, -1 off. Files are named as PX4 names them when it knows the time,
`log/YYYY-MM-DD/HH_MM_SS.ulg` (the host's UTC clock at the start, as PX4 SITL; a second
file in the same second gets `_1`, ...). Everything inside is vehicle time, so a lockstep
run writes the same bytes whatever its speed. Parameter changes while logging become
'P' messages, the vehicle's STATUSTEXTs 'L' messages.
"""

from __future__ import annotations

import os
import sys
import time

from .topics import TOPICS, Context
from .ulog import ULogWriter, field_struct

LOG_EXT = ".ulg"


class Logger:
    def __init__(self, bus, params, frame, log_dir: str, *, sysid: int, info: dict, utc_us=None,
                 wall_utc_s=time.time):
        self.bus = bus
        self.params = params
        self.log_dir = log_dir
        self.info = info
        self.ctx = Context(frame=frame, sysid=sysid, utc_us=utc_us or (lambda t: 0))
        self._wall_utc_s = wall_utc_s
        self._structs = [field_struct(t.fields) for t in TOPICS]
        self.writer: ULogWriter | None = None
        self.current_path: str | None = None
        self.files_written = 0
        self._was_armed = False
        self._booted_log_done = False
        self._ids: list[int] = []
        self._last: list = []
        self._next_us: list[int] = []
        self.calibrating = lambda: False
        self.failed = False  # the log folder could not be written: no more logs this run (as PX4 without SD)
        params.subscribe(self._on_param)

    # -- the task ----------------------------------------------------------------------------
    def task(self, t_us: int) -> None:
        armed = self.bus.vehicle_status.armed
        mode = self.params["SDLOG_MODE"]
        if self.writer is None:
            start = (armed and not self._was_armed) or mode == 2 or (mode == 1 and not self._booted_log_done)
            if mode >= 0 and start and not self.failed:
                self._start(t_us)
        elif mode < 0 or (not armed and self._was_armed and mode != 2):
            self._booted_log_done = True
            self.stop()
        self._was_armed = armed
        if self.writer is not None:
            self._write_due(t_us)

    def _write_due(self, t_us: int) -> None:
        bus = self.bus
        ctx = self.ctx
        w = self.writer
        last, nxt = self._last, self._next_us
        for i, topic in enumerate(TOPICS):
            if t_us < nxt[i]:
                continue
            obj = getattr(bus, topic.slot)
            if obj is last[i] or obj is None:
                continue
            values = topic.build(obj, t_us, ctx)
            last[i] = obj
            if values is None:
                continue
            w.data(self._ids[i], self._structs[i].pack(*values))
            nxt[i] = t_us + topic.interval_ms * 1000

    # -- files ---------------------------------------------------------------------------------
    def _new_path(self) -> str:
        now = time.gmtime(self._wall_utc_s())
        day = os.path.join(self.log_dir, time.strftime("%Y-%m-%d", now))
        os.makedirs(day, exist_ok=True)
        stem = time.strftime("%H_%M_%S", now)
        path, k = os.path.join(day, stem + LOG_EXT), 0
        while os.path.exists(path):
            k += 1
            path = os.path.join(day, f"{stem}_{k}{LOG_EXT}")
        return path

    def _start(self, t_us: int) -> None:
        p = self.params
        self.ctx.cells = int(p["BAT_N_CELLS"]) if "BAT_N_CELLS" in p else 0
        self.ctx.calibrating = self.calibrating()
        try:
            path = self._new_path()
            w = ULogWriter(path, t_us, self.info, {n: p[n] for n in p.names()})
        except OSError as e:
            print(f"fcu: logger: cannot start a log in {self.log_dir}: {e}; logging stops", file=sys.stderr)
            self.failed = True
            return
        self._ids = w.add_topics([(t.name, t.fields) for t in TOPICS])
        self._last = [None] * len(TOPICS)
        self._next_us = [0] * len(TOPICS)
        w.sync()
        self.writer = w
        self.current_path = path

    def stop(self) -> None:
        w, self.writer = self.writer, None
        if w is None:
            return
        err = w.close()
        self.files_written += 1
        self.current_path = None
        if err is not None:
            print(f"fcu: logger: writing {w.path} failed: {err}", file=sys.stderr)

    # -- events while logging --------------------------------------------------------------------
    def on_text(self, severity: int, text: str, t_us: int) -> None:
        if self.writer is not None:
            self.writer.log_string(severity, t_us, text)

    def _on_param(self, name: str, value) -> None:
        if self.writer is not None:
            self.writer.param(name, value)


def log_files(log_dir: str) -> list[str]:
    """Every .ulg under log_dir (one folder level, PX4's session / date folders), oldest first by name."""
    out = []
    try:
        days = sorted(d for d in os.listdir(log_dir) if os.path.isdir(os.path.join(log_dir, d)))
    except OSError:
        return out
    for d in days:
        folder = os.path.join(log_dir, d)
        try:
            names = sorted(n for n in os.listdir(folder) if n.endswith(LOG_EXT))
        except OSError:
            continue
        out.extend(os.path.join(folder, n) for n in names if os.path.isfile(os.path.join(folder, n)))
    return out

