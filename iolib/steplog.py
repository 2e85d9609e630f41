"""Per-step binary logs (sim_states.bin, fcu_steps.bin): a JSON header line, then float64 records.

Writing a row costs one struct.pack into a buffer; the buffer is flushed every few hundred
rows, so a kill loses at most the unflushed tail and never tears the header. `read()` loads
a file into named numpy columns, dropping a torn last record.
"""

from __future__ import annotations

import json
import struct

FORMAT = "fcuemu-steplog-1"


class StepLog:
    def __init__(self, path: str, columns: list[str], meta: dict | None = None, flush_rows: int = 500):
        self.columns = list(columns)
        self._pack = struct.Struct("<%dd" % len(self.columns)).pack
        self._f = open(path, "w+b")
        header = {"format": FORMAT, "columns": self.columns, "meta": meta or {}}
        self._header_bytes = self._f.write((json.dumps(header, sort_keys=True) + "\n").encode())
        self._rows: list[bytes] = []
        self._flush_rows = flush_rows

    def write(self, row) -> None:
        self._rows.append(self._pack(*row))
        if len(self._rows) >= self._flush_rows:
            self.flush()

    def flush(self) -> None:
        if self._rows:
            self._f.write(b"".join(self._rows))
            self._rows.clear()
            self._f.flush()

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
        self._f.close()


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
