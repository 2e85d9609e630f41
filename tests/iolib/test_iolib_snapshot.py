"""Snapshot files (iolib/snapshot.py): the container's checks, whole-object capture, in-place restore."""

import os
import pickle
import stat

import pytest

from fcuemu.iolib import snapshot as snap

_FORMAT = f'"format": {snap.FORMAT_VERSION}'.encode()


class Part:
    def __init__(self, value, other=None):
        self.value = value
        self.other = other
        self.items = [value, value * 2]

    def bump(self):
        self.value += 1


class Holder:
    """Something of the process (not state) that keeps a reference to a part."""

    def __init__(self, part):
        self.part = part
        self.method = part.bump


def _file(**meta):
    return snap.pack({"airframe": "quad", **meta}, {"sim": b"sim-bytes", "fcu": b"fcu-bytes" * 100})


def test_pack_unpack_round_trip():
    meta, parts = snap.unpack(_file(time_us=4000))
    assert meta == {"airframe": "quad", "time_us": 4000}
    assert parts == {"sim": b"sim-bytes", "fcu": b"fcu-bytes" * 100}


@pytest.mark.parametrize("data, words", [
    (b"PK\x03\x04 a zip file", "not an fcuemu snapshot"),
    (b"", "not an fcuemu snapshot"),
    (snap.MAGIC + b"{not json\n", "damaged header"),
    (snap.MAGIC, "damaged header"),
    (_file()[:-10], "truncated"),
    (_file() + b"x", "after the last part"),
    (_file().replace(b"fcu-bytesfcu", b"fcu-bytesFCU", 1), "damaged (SHA-256 mismatch)"),
    (_file().replace(_FORMAT, b'"format": 99'), f"format version 99, this fcuemu reads version {snap.FORMAT_VERSION}"),
])
def test_a_bad_file_is_refused_with_one_line(data, words):
    with pytest.raises(snap.SnapshotError) as e:
        snap.unpack(data, "x.snap")
    assert words in str(e.value) and "\n" not in str(e.value) and str(e.value).startswith("x.snap: ")


def test_read_names_a_missing_file(tmp_path):
    with pytest.raises(snap.SnapshotError, match="cannot read snapshot"):
        snap.read(str(tmp_path / "nothing.snap"))


def test_airframe_check():
    snap.check_airframe({"airframe": "quad", "airframe_digest": "ab"}, "quad", digest="ab")
    with pytest.raises(snap.SnapshotError, match="taken with airframe 'hexa', this vehicle flies 'quad'"):
        snap.check_airframe({"airframe": "hexa"}, "quad")
    with pytest.raises(snap.SnapshotError, match="the airframe file changed"):
        snap.check_airframe({"airframe": "quad", "airframe_digest": "ab"}, "quad", digest="cd")


def test_capture_and_restore_in_place_keep_the_live_objects():
    a = Part(1)
    b = Part(10, other=a)
    holder = Holder(a)
    data = snap.capture({"a": a, "b": b}, values={"k": 7})
    a.value, a.items, b.value, b.other = 99, [], 98, None
    values = snap.restore(data, {"a": a, "b": b})
    assert values == {"k": 7}
    assert (a.value, a.items, b.value) == (1, [1, 2], 10)
    assert b.other is a  # a reference to an anchor is the live anchor
    holder.method()  # the holder's bound method still acts on the restored object
    assert a.value == 2 and holder.part is a


def test_refs_are_referred_to_not_stored():
    config = Part("configuration-data")
    a = Part(1, other=config)
    data = snap.capture({"a": a}, refs={"config": config})
    assert b"configuration-data" not in data
    live_config = Part("live")
    snap.restore(data, {"a": a}, refs={"config": live_config})
    assert a.other is live_config


def test_restore_is_all_or_nothing():
    a = Part(1)
    data = snap.capture({"a": a})
    a.value = 5
    with pytest.raises(snap.SnapshotError, match="this process has b"):
        snap.restore(data, {"b": a})
    with pytest.raises(snap.SnapshotError, match="cannot rebuild"):
        snap.restore(data[:-3], {"a": a})
    assert a.value == 5


class _Shell:
    def __reduce__(self):
        return (os.system, ("echo pwned",))


class _Globals:
    def __reduce__(self):
        return (getattr, (test_capture_and_restore_in_place_keep_the_live_objects, "__globals__"))


@pytest.mark.parametrize("value", [_Shell(), eval, _Globals()])
def test_the_unpickler_builds_only_vehicle_state(value):
    data = pickle.dumps({"anchors": {}, "values": {"x": value}}, protocol=5)
    with pytest.raises(snap.SnapshotError, match="cannot rebuild"):
        snap.restore(data, {})


def test_snapshot_directory_is_private(tmp_path):
    d = snap.ensure_snapshot_dir(str(tmp_path / "state"))
    assert stat.S_IMODE(os.stat(d).st_mode) & 0o077 == 0
    os.chmod(d, 0o777)
    with pytest.raises(snap.SnapshotError, match="others can write"):
        snap.ensure_snapshot_dir(d)
    assert snap.slot_path(d, 3).endswith("slot-3.fcuemu-snapshot")
    assert snap.part_path(d, 3, "sim") == snap.slot_path(d, 3) + ".sim-part"
