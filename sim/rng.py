"""Deterministic random streams: one independent stream per consumer, derived from the run seed.

Each stream is numpy's PCG64 seeded with SeedSequence(seed, spawn_key=(key,)), so streams do not
depend on each other or on the order in which consumers draw; the same seed gives bit-identical
draws on every platform (for a given numpy). Normals are drawn a batch at a time and handed out
as Python floats (one numpy call per `batch` values).
"""

from __future__ import annotations

STREAMS = {"accel": 1, "gyro": 2, "mag": 3, "baro": 4, "gps": 5, "wind": 6, "failures": 7, "range": 8}


class NormalStream:
    """Standard normal deviates, batched."""

    __slots__ = ("_gen", "_buf", "_i", "_batch")

    def __init__(self, seed: int, name: str, batch: int = 4096):
        import numpy as np  # here, not at the top: the launcher reads airframes without numpy's 60 ms

        key = STREAMS[name]
        ss = np.random.SeedSequence(int(seed) % (1 << 128), spawn_key=(key,))
        self._gen = np.random.Generator(np.random.PCG64(ss))
        self._batch = batch
        self._buf: list[float] = []
        self._i = 0

    # Snapshots: the generator and the draws not yet handed out (as one float64 block, not a list).
    def __getstate__(self):
        from array import array

        return {"gen": self._gen, "rest": array("d", self._buf[self._i:]).tobytes(), "batch": self._batch}

    def __setstate__(self, state) -> None:
        from array import array

        rest = array("d")
        rest.frombytes(state["rest"])
        self._gen, self._batch, self._buf, self._i = state["gen"], state["batch"], rest.tolist(), 0

    def normal(self) -> float:
        i = self._i
        if i >= len(self._buf):
            self._buf = self._gen.standard_normal(self._batch).tolist()
            i = 0
        self._i = i + 1
        return self._buf[i]

    def take(self, n: int) -> list[float]:
        i = self._i
        if i + n > len(self._buf):
            self._buf = self._buf[i:] + self._gen.standard_normal(self._batch).tolist()
            i = 0
        self._i = i + n
        return self._buf[i:i + n]
