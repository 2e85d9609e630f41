"""The fcu's part of a snapshot: the firmware core and where its schedule stands.

The core is captured whole (iolib.snapshot): `Firmware` and each component it holds (the bus
and its topics, estimator, control chain with integrators and filters, commander with modes,
failsafe timers and home, mission and its progress, parameters, battery estimator, frame,
cruise speed), so state added to any of them later is captured without a change here. The
firmware and its components are the anchors: restored in place, so the shell (links,
telemetry, the parameter and mission servers, the scheduler's bound task methods), which
may hold them, keeps working on the same objects. The shell must not hold anything deeper
in the core (tests/fcu/test_snapshot.py checks). The scheduler's timing is stored beside.

The shell's lockstep fields follow from these: the last sensor time is the core's time (or
none before the first tick), and the cached controls answer only a repeated sample, which a
sim standing at a cycle boundary never sends.
"""

from __future__ import annotations

import dataclasses

from fcuemu.iolib import snapshot as snap

PART = "fcu"


def _component(value) -> bool:
    """A mutable object of ours that the core holds (frozen values and plain data are not anchors)."""
    cls = type(value)
    if not cls.__module__.startswith("fcuemu."):
        return False
    if dataclasses.is_dataclass(value) and cls.__dataclass_params__.frozen:
        return False
    return hasattr(value, "__dict__") or bool(getattr(cls, "__slots__", ()))


def anchors(fw) -> dict:
    out = {"firmware": fw}
    for name, value in vars(fw).items():
        if _component(value):
            out[f"firmware.{name}"] = value
    return out


def capture(fw, sched) -> bytes:
    return snap.capture(anchors(fw), values={"scheduler": sched.timing()})


def load(data: bytes, fw, what: str = "snapshot") -> snap.Loaded:
    """The part unpickled for this firmware, not applied yet (SnapshotError if it cannot be)."""
    return snap.load(data, anchors(fw), what=what)


def apply(loaded: snap.Loaded, sched) -> None:
    sched.set_timing(loaded.apply()["scheduler"])


def restore(data: bytes, fw, sched, what: str = "snapshot") -> None:
    apply(load(data, fw, what), sched)


def started(sched) -> bool:
    """Whether the firmware has ticked (the shell's last sensor time is the core's time)."""
    return bool(sched.timing()["started"])
