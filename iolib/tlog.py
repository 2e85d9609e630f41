"""pymavlink's .tlog: per frame an 8-byte big-endian time (microseconds since the Unix epoch), then the frame.

One writer for every program. The clock is the caller's: the fcu stamps frames with vehicle
time (plus its fixed --utc-start), so a lockstep run's log does not depend on the wall
clock; the ground station stamps them with the wall clock. Writes are serialised, since a
ground station writes from its receiver thread and its main thread. A write that fails (a full
disk) stops the log there (`error`, `on_error(text)` once); the program goes on, and the file
holds every whole frame before it.
"""

from __future__ import annotations

import os
import struct
import threading
import time

_STAMP = struct.Struct(">Q").pack


def wall_clock_us() -> int:
    return int(time.time() * 1e6)


class TlogWriter:
    def __init__(self, path: str, clock_us=wall_clock_us, on_error=None):
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        self.path = path
        self.error: str | None = None
        self._on_error = on_error
        self._clock_us = clock_us
        self._f = open(path, "wb", buffering=1 << 16)
        self._lock = threading.Lock()

    def write(self, frame: bytes, t_us: int | None = None) -> None:
        stamp = _STAMP(self._clock_us() if t_us is None else t_us)
        failed = None
        with self._lock:
            if self._f is not None:
                try:
                    self._f.write(stamp + bytes(frame))
                except OSError as e:
                    failed = self._fail(e)
        if failed is not None and self._on_error is not None:
            self._on_error(failed)  # outside the lock: telling someone may log a frame again

    __call__ = write

    def _fail(self, e: OSError) -> str:
        self.error = f"{self.path}: write failed ({e.strerror or e}); logging stopped"
        f, self._f = self._f, None
        try:
            f.close()
        except OSError:
            pass
        return self.error

    def close(self) -> None:
        failed = None
        with self._lock:
            if self._f is not None:
                try:
                    self._f.close()
                except OSError as e:
                    failed = self._fail(e)
                self._f = None
        if failed is not None and self._on_error is not None:
            self._on_error(failed)
