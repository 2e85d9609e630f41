"""Per-step binary logs (sim_states.bin, fcu_steps.bin): a JSON header line, then float64 records.

Writing a row costs one struct.pack into a buffer; the buffer is flushed every few hundred
rows, so a kill loses at most the unflushed tail and never tears the header. A write that fails
(a full disk) stops the log there: `error` says why, `on_error(text)` is told once, the file
keeps every whole record before it (never a gap, never a record after a torn one), and the
program goes on. `read()` loads a file into named numpy columns, dropping a torn last record.
"""

from __future__ import annotations

import json
import struct

FORMAT = "fcuemu-steplog-1"


class StepLog:
    def __init__(self, path: str, columns: list[str], meta: dict | None = None, flush_rows: int = 500,
                 on_error=None):
        self.path = path
        self.error: str | None = None
        self._on_error = on_error
        self.columns = list(columns)
        self._pack = struct.Struct("<%dd" % len(self.columns)).pack
        self._f = open(path, "w+b")
        header = {"format": FORMAT, "columns": self.columns, "meta": meta or {}}
        self._header_bytes = self._f.write((json.dumps(header, sort_keys=True) + "\n").encode())
        self._f.flush()  # on disk at once: a log killed before its first rows still says what it is
        self._rows: list[bytes] = []
        self._flush_rows = flush_rows

    def write(self, row) -> None:
        if self._f is None:
            return
        self._rows.append(self._pack(*row))
        if len(self._rows) >= self._flush_rows:
            self.flush()

    def flush(self) -> None:
        if self._rows and self._f is not None:
            try:
                self._f.write(b"".join(self._rows))
                self._f.flush()
            except OSError as e:
                self._fail(e)
        self._rows.clear()

    def _fail(self, e: OSError) -> None:
        self.error = f"{self.path}: write failed ({e.strerror or e}); logging stopped"
        try:
            self._f.close()
        except OSError:
            pass
        self._f = None
        if self._on_error is not None:
            self._on_error(self.error)

    def cut(self, after_us: int) -> None:
        """Drop every row whose first column (t_us) is later than `after_us`: after a restore the
        log holds the vehicle's history as it now stands. The rows are in time order (a cut keeps
        them so), so the cut point is found by bisection."""
        self.flush()
        f = self._f
        size = len(self.columns) * 8
        start = self._header_bytes
        lo, hi = 0, (f.seek(0, 2) - start) // size
        while lo < hi:
            mid = (lo + hi) // 2
            f.seek(start + mid * size)
            if struct.unpack("<d", f.read(8))[0] <= after_us:
                lo = mid + 1
            else:
                hi = mid
        f.seek(start + lo * size)
        f.truncate()

    def close(self) -> None:
        self.flush()
        if self._f is not None:
            try:
                self._f.close()
            except OSError as e:
                self._fail(e)
            self._f = None


class StepLogData(dict):
    """Column name -> numpy array, plus `.meta` and `.columns`."""

    meta: dict
    columns: list


def read(path: str) -> StepLogData:
    import numpy as np

    with open(path, "rb") as f:
        header = json.loads(f.readline())
        if header.get("format") != FORMAT:
            raise ValueError(f"{path}: not an fcuemu step log")
        raw = f.read()
    cols = header["columns"]
    n = len(raw) // (8 * len(cols))
    data = np.frombuffer(raw[: n * 8 * len(cols)], dtype="<f8").reshape(n, len(cols))
    out = StepLogData({c: data[:, i] for i, c in enumerate(cols)})
    out.meta = header.get("meta", {})
    out.columns = cols
    return out
