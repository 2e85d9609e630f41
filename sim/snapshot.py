"""The sim's part of a snapshot: the plant and where the lockstep cycle stands.

The plant is captured whole (iolib.snapshot): rigid body and rotors, motor currents, battery,
wind and its gust process, the sensors' schedules, held values and random streams, the faults;
the code built from the airframe is rebuilt on restore (Plant.__getstate__). The airframe
itself is configuration: it is referred to, not stored, and a snapshot loads only into a sim
flying the same airframe (name and digest in the file's meta). The lockstep counter `k`
(which cycles carry GPS, truth and battery) is stored beside it.
"""

from __future__ import annotations

import dataclasses
import hashlib

from fcuemu.iolib import snapshot as snap

PART = "sim"


def airframe_digest(airframe) -> str:
    """SHA-256 over the airframe's values (not where they were read from)."""
    values = [(f.name, getattr(airframe, f.name)) for f in dataclasses.fields(airframe) if f.name != "sources"]
    return hashlib.sha256(repr(values).encode()).hexdigest()[:16]


def meta(plant) -> dict:
    return {"airframe": plant.airframe.name, "airframe_digest": airframe_digest(plant.airframe),
            "time_us": plant.time_us}


def capture(plant, k: int) -> bytes:
    return snap.capture({"plant": plant}, refs={"airframe": plant.airframe}, values={"k": int(k)})


def check(file_meta: dict, plant, what: str = "snapshot") -> None:
    """SnapshotError unless the snapshot was taken with this plant's airframe."""
    snap.check_airframe(file_meta, plant.airframe.name, what, airframe_digest(plant.airframe))


def restore(data: bytes, plant, what: str = "snapshot") -> int:
    """Put the plant into the part's state; returns the lockstep counter k."""
    return int(snap.restore(data, {"plant": plant}, refs={"airframe": plant.airframe}, what=what)["k"])
