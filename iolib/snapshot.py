"""Snapshot files and state capture: the complete state of a lockstep vehicle in one file.

A file is
    MAGIC (one line), then one JSON line {"format": FORMAT_VERSION, "meta": {...},
    "parts": [{"name", "bytes", "sha256"}, ...]}, then the parts' bytes in that order.
`meta` says what the state belongs to (airframe name and digest, vehicle time); each process
owns one part (the sim "sim", the fcu "fcu") and reads only its own. `unpack` checks the magic
line, the format version, every part's length (a truncated file) and SHA-256 (a damaged one)
before anything is unpickled, and says what is wrong in one line (SnapshotError).

State is captured as whole objects, so state that is added to them later is captured too:
`capture(anchors)` pickles the state (`__getstate__`) of each named live object, an "anchor",
with every reference to another anchor stored by its name. `restore(data, anchors)` unpickles
with those names bound to the restoring process's own live anchors and then sets each anchor's
state in place: whatever holds an anchor (a link holding the firmware's parameters, a
scheduler holding its bound task methods) keeps the same object, now in the snapshot's
state. Nothing changes unless the whole part unpickled. A class keeps its process wiring
(callbacks, open files, derived code objects) out of its state with `__getstate__` /
`__setstate__`; sockets and files refuse to pickle, so such a field shows at once.

Unpickling is data-driven code: load only snapshots you made. As a second line of defence
the unpickler resolves only classes of fcuemu, numpy's arrays and random generators,
pymavlink's messages and a few plain builtins.
"""

from __future__ import annotations

import builtins
import hashlib
import io
import json
import os
import pickle
import stat
import tempfile

from .files import atomic_write

MAGIC = b"FCUEMU-SNAPSHOT\n"
# The layout of the captured state: raised whenever an anchor's state changes shape (a snapshot
# from an older build is then refused in one line at load, not a failure some steps later).
FORMAT_VERSION = 2  # 2: the sim's obstacle contact is its own object (sim/contact.py)
SUFFIX = ".fcuemu-snapshot"


class SnapshotError(ValueError):
    """A snapshot that cannot be used here; the message says why in one line."""


# -- the file ----------------------------------------------------------------------------------
def pack(meta: dict, parts: dict) -> bytes:
    header = {"format": FORMAT_VERSION, "meta": meta,
              "parts": [{"name": n, "bytes": len(b), "sha256": hashlib.sha256(b).hexdigest()}
                        for n, b in parts.items()]}
    return b"".join([MAGIC, json.dumps(header, sort_keys=True).encode() + b"\n", *parts.values()])


def unpack(data: bytes, what: str = "snapshot") -> tuple[dict, dict]:
    """(meta, {part name: bytes}) of a snapshot file's contents, or SnapshotError."""
    if not data.startswith(MAGIC):
        raise SnapshotError(f"{what}: not an fcuemu snapshot")
    end = data.find(b"\n", len(MAGIC))
    try:
        if end < 0:
            raise ValueError("no header line")
        header = json.loads(data[len(MAGIC):end])
        version = header["format"]
        meta = header["meta"]
        table = [(p["name"], int(p["bytes"]), p["sha256"]) for p in header["parts"]]
    except (ValueError, KeyError, TypeError):
        raise SnapshotError(f"{what}: damaged header (truncated or not an fcuemu snapshot)") from None
    if version != FORMAT_VERSION:
        raise SnapshotError(f"{what}: snapshot format version {version}, this fcuemu reads version {FORMAT_VERSION}")
    parts, pos = {}, end + 1
    total = pos + sum(n for _, n, _ in table)
    if len(data) < total:
        raise SnapshotError(f"{what}: truncated ({len(data)} of {total} bytes)")
    if len(data) > total:
        raise SnapshotError(f"{what}: {len(data) - total} bytes after the last part (damaged)")
    for name, n, digest in table:
        chunk = data[pos:pos + n]
        if hashlib.sha256(chunk).hexdigest() != digest:
            raise SnapshotError(f"{what}: part {name!r} is damaged (SHA-256 mismatch)")
        parts[name] = chunk
        pos += n
    return meta, parts


def read(path: str) -> tuple[dict, dict]:
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise SnapshotError(f"cannot read snapshot {path}: {e.strerror or e}") from None
    return unpack(data, path)


def write(path: str, meta: dict, parts: dict, durable: bool = True) -> None:
    """Atomically (never a torn file), mode 0600; `durable=False` skips the fsync, for a file that
    is read at once and then dropped (a part on its way to the other process, a slot to load)."""
    atomic_write(path, pack(meta, parts), mode=0o600, durable=durable)


def check_airframe(meta: dict, name: str, what: str = "snapshot", digest: str | None = None) -> None:
    have = meta.get("airframe")
    if have != name:
        raise SnapshotError(f"{what}: taken with airframe {have!r}, this vehicle flies {name!r}")
    if digest is not None and meta.get("airframe_digest") != digest:
        raise SnapshotError(f"{what}: airframe {name!r} differs from the one the snapshot was taken with "
                            "(the airframe file changed)")


# -- the snapshot directory: numbered slots, private to the user --------------------------------------
def default_snapshot_dir(sysid: int) -> str:
    """Where a vehicle with this system id keeps its snapshot slots unless told otherwise."""
    uid = os.getuid() if hasattr(os, "getuid") else 0
    return os.path.join(tempfile.gettempdir(), f"fcuemu-{uid}", f"vehicle-{sysid}")


def ensure_snapshot_dir(path: str) -> str:
    """Create `path` (mode 0700) if needed; refuse one another user could write into."""
    os.makedirs(path, mode=0o700, exist_ok=True)
    parent = os.path.dirname(os.path.abspath(path))
    for d in (parent, path) if os.path.basename(parent).startswith("fcuemu-") else (path,):
        st = os.stat(d)
        if hasattr(os, "getuid") and (st.st_uid != os.getuid() or st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)):
            raise SnapshotError(f"snapshot directory {d} belongs to someone else or others can write to it")
    return path


def slot_path(snapshot_dir: str, slot: int) -> str:
    return os.path.join(snapshot_dir, f"slot-{int(slot)}{SUFFIX}")


def part_path(snapshot_dir: str, slot: int, part: str) -> str:
    """Where one process leaves its part of a slot for the other to merge (the sim's, for the fcu)."""
    return f"{slot_path(snapshot_dir, slot)}.{part}-part"


# -- state capture ------------------------------------------------------------------------------
_BUILTINS = {"set", "frozenset", "complex", "slice", "range", "bytearray", "object"}
_MODULES = ("fcuemu.", "numpy.random", "numpy.core.multiarray", "numpy._core.multiarray", "numpy.core.numeric",
            "numpy._core.numeric", "pymavlink.dialects.", "collections", "copyreg", "_codecs")


def _getattr(obj, name: str):
    """getattr for bound methods in a snapshot; no dunder names (no way out to a module's globals)."""
    if name.startswith("__"):
        raise pickle.UnpicklingError(f"attribute {name!r} refused")
    return getattr(obj, name)


class _Pickler(pickle.Pickler):
    def __init__(self, f, names: dict):
        super().__init__(f, protocol=pickle.HIGHEST_PROTOCOL)
        self._names = names  # id(anchor) -> name

    def persistent_id(self, obj):
        return self._names.get(id(obj))


class _Unpickler(pickle.Unpickler):
    def __init__(self, f, anchors: dict):
        super().__init__(f)
        self._anchors = anchors

    def persistent_load(self, pid):
        try:
            return self._anchors[pid]
        except KeyError:
            raise pickle.UnpicklingError(f"snapshot refers to {pid!r}, which this process does not have") from None

    def find_class(self, module, name):
        if module == "builtins":
            if name == "getattr":
                return _getattr
            if name in _BUILTINS:
                return getattr(builtins, name)
        elif module == "numpy" and name in ("dtype", "ndarray"):
            import numpy

            return getattr(numpy, name)
        elif module.startswith(_MODULES):
            return super().find_class(module, name)
        raise pickle.UnpicklingError(f"{module}.{name} is not part of a vehicle's state")


def capture(anchors: dict, refs: dict | None = None, values: dict | None = None) -> bytes:
    """The pickled state of the named live objects (see the module docstring).

    `refs`: objects referred to by name but not captured (configuration both ends must already
    share, e.g. the airframe); `values`: plain values stored beside the states."""
    names = {id(obj): name for name, obj in {**(refs or {}), **anchors}.items()}
    buf = io.BytesIO()
    _Pickler(buf, names).dump({"anchors": {name: obj.__getstate__() for name, obj in anchors.items()},
                               "values": dict(values or {})})
    return buf.getvalue()


class Loaded:
    """A part unpickled against this process's anchors and not applied yet (nothing has changed)."""

    def __init__(self, anchors: dict, states: dict, values: dict):
        self.anchors, self.states, self.values = anchors, states, values

    def apply(self) -> dict:
        """Set the anchors to the loaded states; returns the stored values."""
        for name, obj in self.anchors.items():
            set_state(obj, self.states[name])
        return self.values


def load(data: bytes, anchors: dict, refs: dict | None = None, what: str = "snapshot") -> Loaded:
    """Unpickle a part for these live anchors (SnapshotError if it cannot be), changing nothing."""
    try:
        loaded = _Unpickler(io.BytesIO(data), {**(refs or {}), **anchors}).load()
        states, values = loaded["anchors"], loaded["values"]
    except Exception as e:  # noqa: BLE001 - any failure to rebuild the state is one answer
        raise SnapshotError(f"{what}: cannot rebuild the state ({type(e).__name__}: {e})") from None
    if set(states) != set(anchors):
        raise SnapshotError(f"{what}: holds the state of {', '.join(sorted(states))}, this process has "
                            f"{', '.join(sorted(anchors))}")
    return Loaded(anchors, states, values)


def restore(data: bytes, anchors: dict, refs: dict | None = None, what: str = "snapshot") -> dict:
    """Set the named live objects to the state in `data`, all or nothing (else SnapshotError);
    returns the stored values."""
    return load(data, anchors, refs, what).apply()


def set_state(obj, state) -> None:
    """Put `state` (as `__getstate__` gave it) into the live `obj`, as unpickling would into a new one."""
    setter = getattr(obj, "__setstate__", None)
    if setter is not None:
        setter(state)
        return
    slots = None
    if isinstance(state, tuple) and len(state) == 2:
        state, slots = state
    if state is not None:
        d = obj.__dict__
        d.clear()
        d.update(state)
    if slots:
        for k, v in slots.items():
            object.__setattr__(obj, k, v)
