"""Per-step binary log: one JSON header line, then little-endian float64 records.

Writing a row costs one struct.pack into a buffer; the buffer is flushed every
few hundred rows, so a kill loses at most the unflushed tail and never tears
the header. `tools.steplog.read()` loads such a file into named numpy columns.
"""

from __future__ import annotations

import json
import struct


class StepLog:
    def __init__(self, path: str, columns: list[str], meta: dict | None = None, flush_rows: int = 500):
        self.columns = list(columns)
        self._pack = struct.Struct("<%dd" % len(self.columns)).pack
        self._f = open(path, "wb")
        header = {"format": "fcuemu-steplog-1", "columns": self.columns, "meta": meta or {}}
        self._f.write((json.dumps(header, sort_keys=True) + "\n").encode())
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

    def close(self) -> None:
        self.flush()
        self._f.close()
