"""The MAVLink log protocol (PX4's mavlink_log_handler): the flight logs on the SD card, listed and downloaded.

LOG_REQUEST_LIST (start, end) -> LOG_ENTRY per log in the range (id 0-based, num_logs,
last_log_num, time_utc, size); no logs: one LOG_ENTRY with num_logs 0. A new list
(start 0) rescans the log folder; the ids stay fixed until then. LOG_REQUEST_DATA (id, ofs,
count) -> LOG_DATA of 90 bytes each from ofs, the last one shorter; an offset at or past the
end gets one LOG_DATA with count 0. A request for an id that was never listed, or before any
list, is ignored (as PX4). LOG_ERASE deletes every log but the one being written;
LOG_REQUEST_END stops whatever is being sent. Each link has its own session.

Nothing is sent from the message handler: `pump` (the `transfers` task) sends as much per tick
as the link allows, so a download never holds up the control loop.
"""

from __future__ import annotations

import calendar
import os
import time

from fcuemu.iolib.fast import Encoder

from ..logger.logger import log_files

from .dialect import mavlink as m

DATA_LEN = 90  # LOG_DATA.data
ENTRY_FRAME_BYTES = 26
DATA_FRAME_BYTES = 109


class _Session:
    __slots__ = ("entries", "next_entry", "last_entry", "listing", "log_id", "fh", "ofs", "remaining", "sending")

    def __init__(self, entries):
        self.entries = entries  # [(path, size, time_utc)]
        self.next_entry = self.last_entry = 0
        self.listing = False
        self.log_id = -1
        self.fh = None
        self.ofs = self.remaining = 0
        self.sending = False

    def close_file(self) -> None:
        if self.fh is not None:
            self.fh.close()
            self.fh = None
        self.log_id = -1


def _time_utc(path: str) -> int:
    """PX4's date of a log: from YYYY-MM-DD/HH_MM_SS.ulg when the name carries it, else the file's mtime."""
    day = os.path.basename(os.path.dirname(path))
    stem = os.path.basename(path)[:8]
    try:
        return calendar.timegm(time.strptime(f"{day} {stem}", "%Y-%m-%d %H_%M_%S"))
    except ValueError:
        try:
            return int(os.path.getmtime(path))
        except OSError:
            return 0


class LogServer:
    MESSAGES = ("LOG_REQUEST_LIST", "LOG_REQUEST_DATA", "LOG_ERASE", "LOG_REQUEST_END")

    def __init__(self, log_dir: str | None, current_log=lambda: None):
        self.log_dir = log_dir
        self.current_log = current_log  # the path being written, never erased
        self.sessions: dict = {}  # endpoint -> _Session
        self._encoders: dict = {}  # endpoint -> LOG_DATA on the fast path (iolib/fast.py)
        self.stats = {"entries_sent": 0, "data_sent": 0, "bytes_sent": 0}

    @property
    def active(self) -> bool:
        return bool(self.sessions) and any(s.listing or s.sending for s in self.sessions.values())

    def _scan(self) -> list:
        if self.log_dir is None:
            return []
        out = []
        for path in log_files(self.log_dir):
            try:
                size = os.path.getsize(path)
            except OSError:
                continue
            out.append((path, size, _time_utc(path)))
        return out

    # -- requests ------------------------------------------------------------------------
    def handle(self, ep, msg) -> None:
        t = msg.get_type()
        s = self.sessions.get(ep)
        if t == "LOG_REQUEST_LIST":
            if s is None or msg.start == 0:
                if s is not None:
                    s.close_file()
                s = self.sessions[ep] = _Session(self._scan())
            n = len(s.entries)
            s.sending = False
            if n:
                s.next_entry = min(msg.start, n - 1)
                s.last_entry = min(msg.end, n - 1)
                if s.last_entry < s.next_entry:
                    s.last_entry = s.next_entry
            else:
                s.next_entry = s.last_entry = 0
            s.listing = True
        elif t == "LOG_REQUEST_DATA":
            if s is None or not 0 <= msg.id < len(s.entries):
                return
            s.listing = False
            if s.log_id != msg.id:
                s.close_file()
                try:
                    s.fh = open(s.entries[msg.id][0], "rb")  # noqa: SIM115 - kept open across ticks
                except OSError:
                    s.fh = None
                s.log_id = msg.id
            size = s.entries[msg.id][1]
            s.ofs = msg.ofs
            s.remaining = min(msg.count, max(0, size - msg.ofs))
            s.sending = True
        elif t == "LOG_ERASE":
            if s is not None:
                s.close_file()
            self.sessions.pop(ep, None)
            self._erase()
        elif t == "LOG_REQUEST_END":
            if s is not None:
                s.close_file()
                s.listing = s.sending = False
            self.sessions.pop(ep, None)

    def _erase(self) -> None:
        keep = self.current_log()
        for path, _, _ in self._scan():
            if path != keep:
                try:
                    os.unlink(path)
                except OSError:
                    pass
        if self.log_dir is not None:
            for d in os.listdir(self.log_dir) if os.path.isdir(self.log_dir) else ():
                try:
                    os.rmdir(os.path.join(self.log_dir, d))  # only the emptied ones go
                except OSError:
                    pass

    # -- sending --------------------------------------------------------------------------
    def pump(self, ep, room_bytes: int) -> int:
        """Send what fits in `room_bytes` on `ep`; returns the bytes queued."""
        s = self.sessions.get(ep)
        if s is None:
            return 0
        used = 0
        n = len(s.entries)
        while s.listing and used + ENTRY_FRAME_BYTES <= room_bytes:
            i = s.next_entry
            if n:
                _, size, date = s.entries[i]
                ep.queue(m.MAVLink_log_entry_message(i, n, s.last_entry, date, size))
            else:
                ep.queue(m.MAVLink_log_entry_message(0, 0, 0, 0, 0))
            used += ENTRY_FRAME_BYTES
            self.stats["entries_sent"] += 1
            if i >= s.last_entry:
                s.listing = False
            else:
                s.next_entry = i + 1
        while s.sending and used + DATA_FRAME_BYTES <= room_bytes:
            want = min(DATA_LEN, s.remaining)
            data = b""
            if want and s.fh is not None:
                try:
                    s.fh.seek(s.ofs)
                    data = s.fh.read(want)
                except OSError:
                    data = b""
            enc = self._encoders.get(ep)
            if enc is None:
                enc = self._encoders[ep] = Encoder(m.MAVLink_log_data_message, ep.mav)
            ep.queue_packed(enc.pack(s.log_id, s.ofs, len(data), data.ljust(DATA_LEN, b"\0")))
            used += DATA_FRAME_BYTES
            self.stats["data_sent"] += 1
            self.stats["bytes_sent"] += len(data)
            s.ofs += len(data)
            s.remaining -= len(data)
            if len(data) < DATA_LEN or s.remaining <= 0:
                s.sending = False
        return used

    def forget(self, ep) -> None:
        s = self.sessions.pop(ep, None)
        if s is not None:
            s.close_file()

    def close(self) -> None:
        for s in self.sessions.values():
            s.close_file()
        self.sessions.clear()
