"""MilVehicle snapshots: exact continuation at several times, reset, MIL files as the processes write them,
bad files refused with nothing changed."""

import numpy as np
import pytest

from fcuemu.iolib import snapshot as snap
from fcuemu.tools.mil import MilVehicle
from fcuemu.tools.scenario.drivers import MilDriver

from .flight_plan import END_US, SCENARIO, SNAPSHOT_TIMES_US, after_restore, fly_to


def _rows(v):
    sim, fcu = v.arrays()
    return {**{f"sim.{k}": a for k, a in sim.items()}, **{f"fcu.{k}": a for k, a in fcu.items()}}


def _same(a: dict, b: dict, tail: int | None = None):
    for k in a:
        x = a[k] if tail is None else a[k][-tail:]
        assert x.tobytes() == b[k].tobytes(), k


@pytest.fixture(scope="module")
def uninterrupted():
    d = MilDriver(SCENARIO)
    fly_to(d, END_US, set())
    return _rows(d.v)


def test_snapshot_restore_continue_is_exact_at_several_times(uninterrupted, tmp_path):
    d = MilDriver(SCENARIO)
    done = set()
    files = {}
    for t in SNAPSHOT_TIMES_US:
        fly_to(d, t, done)
        files[t] = d.v.snapshot(str(tmp_path / f"{t}.snap"))
    fly_to(d, 9_000_000, done)
    for t in SNAPSHOT_TIMES_US:
        assert d.v.restore(str(tmp_path / f"{t}.snap")) == t  # the same vehicle, back in time
        done = after_restore(t)
        fly_to(d, END_US, done)
        _same(uninterrupted, _rows(d.v))  # the whole history as it now stands, bit for bit
        fresh = MilDriver(SCENARIO)  # a fresh vehicle, from the bytes
        fresh.v.restore(files[t])
        fly_to(fresh, END_US, after_restore(t))
        rows = _rows(fresh.v)
        assert rows["sim.t_us"][0] == t + 4000
        _same(uninterrupted, rows, tail=len(rows["sim.t_us"]))


def test_reset_goes_back_to_the_start(uninterrupted):
    d = MilDriver(SCENARIO)
    fly_to(d, 4_000_000, set())
    assert d.v.fw.bus.vehicle_status.armed
    assert d.v.reset() == 0
    assert not d.v.fw.bus.vehicle_status.armed and not d.v.fw.mission.items and d.v.sim_rows == []
    fly_to(d, END_US, set())
    _same(uninterrupted, _rows(d.v))


def _bad_files(good: bytes, tmp_path):
    meta, parts = snap.unpack(good)
    other = MilVehicle("seed001", seed=4).snapshot()
    yield "another airframe", other, "taken with airframe 'seed001', this vehicle flies 'luukkonen'"
    yield "another format", good.replace(f'"format": {snap.FORMAT_VERSION}'.encode(), b'"format": 99', 1), "format version 99"
    yield "truncated", good[: len(good) // 2], "truncated"
    yield "foreign", b"\x89PNG\r\n\x1a\n" + good[8:], "not an fcuemu snapshot"
    yield "no fcu part", snap.pack(meta, {"sim": parts["sim"]}), "lacks the sim or the fcu part"


def test_bad_snapshots_are_refused_and_change_nothing(tmp_path):
    d = MilDriver(SCENARIO)
    fly_to(d, 3_000_000, set())
    good = d.v.snapshot()
    before = (d.v.plant.__getstate__()["_x"], d.v.fw.time_us, len(d.v.sim_rows), d.v.k)
    for what, data, words in _bad_files(good, tmp_path):
        path = tmp_path / f"{what}.snap"
        path.write_bytes(data)
        with pytest.raises(snap.SnapshotError) as e:
            d.v.restore(str(path))
        assert words in str(e.value) and "\n" not in str(e.value), what
        assert (d.v.plant.__getstate__()["_x"], d.v.fw.time_us, len(d.v.sim_rows), d.v.k) == before, what
