"""Read the per-step binary logs the sim (sim_states.bin) and fcu (fcu_steps.bin) write.

Format: one JSON header line {"format": "fcuemu-steplog-1", "columns": [...], "meta": {...}},
then little-endian float64 records of len(columns) values each. A torn last record
(the writer was killed mid-flush) is dropped.
"""

from __future__ import annotations

import json

import numpy as np


class StepLogData(dict):
    """Column name -> numpy array, plus `.meta` and `.columns`."""

    meta: dict
    columns: list


def read(path: str) -> StepLogData:
    with open(path, "rb") as f:
        header = json.loads(f.readline())
        if header.get("format") != "fcuemu-steplog-1":
            raise ValueError(f"{path}: not an fcuemu step log")
        raw = f.read()
    cols = header["columns"]
    n = len(raw) // (8 * len(cols))
    data = np.frombuffer(raw[: n * 8 * len(cols)], dtype="<f8").reshape(n, len(cols))
    out = StepLogData({c: data[:, i] for i, c in enumerate(cols)})
    out.meta = header.get("meta", {})
    out.columns = cols
    return out
