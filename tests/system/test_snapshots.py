"""Snapshots of the real processes: exact continuation over UDP and the serial link (a mission in
progress, faults before and after), a fresh vehicle from a file (also one MIL wrote), reset, bad files
refused with the vehicle unchanged."""

import json
import os

import pytest

from fcuemu.iolib import snapshot as snap
from fcuemu.tools.mil import MilVehicle
from fcuemu.tools.scenario.drivers import MilDriver, PilDriver
from fcuemu.tools.vehicle import VehicleError

from ..tools.flight_plan import END_US, SCENARIO, SNAPSHOT_TIMES_US, after_restore, fly_to

LOGS = ("sim_states.bin", "fcu_steps.bin")


def _bytes(d):
    return {name: open(os.path.join(d, name), "rb").read() for name in LOGS}


def _records(d):
    """Each log's columns and record bytes: all but the header's meta, which names the system id
    (two vehicles started side by side may get different instances)."""
    out = {}
    for name, data in _bytes(d).items():
        end = data.index(b"\n") + 1
        out[name] = (json.loads(data[:end])["columns"], data[end:])
    return out


def _rows(data: bytes):
    """The records of a step log (after its header line), as bytes per row."""
    end = data.index(b"\n") + 1
    width = 8 * len(json.loads(data[:end])["columns"])
    return [data[i:i + width] for i in range(end, len(data), width)]


@pytest.mark.parametrize("link", ["udp", "serial"])
def test_snapshot_restore_continue_is_byte_identical(tmp_path, link):
    a = PilDriver(SCENARIO, link=link, log_dir=str(tmp_path / "a"))
    try:
        fly_to(a, END_US, set())
        end_truth = a.v.truth()
    finally:
        a.stop()
    uninterrupted = _bytes(tmp_path / "a")
    uninterrupted_records = _records(tmp_path / "a")
    b = PilDriver(SCENARIO, link=link, log_dir=str(tmp_path / "b"))
    try:
        done = set()
        for t in SNAPSHOT_TIMES_US:
            fly_to(b, t, done)
            b.v.snapshot(str(tmp_path / f"{t}.snap"))
        fly_to(b, 9_000_000, done)
        for t in reversed(SNAPSHOT_TIMES_US):  # back in time on the same vehicle, several times
            assert b.v.restore(str(tmp_path / f"{t}.snap")) == t / 1e6
            fly_to(b, END_US, after_restore(t))
            assert b.v.truth() == end_truth, t
    finally:
        b.stop()
    assert _records(tmp_path / "b") == uninterrupted_records  # the whole history as it now stands
    c = PilDriver(SCENARIO, link=link, log_dir=str(tmp_path / "c"))  # a fresh vehicle from a file
    try:
        t = SNAPSHOT_TIMES_US[1]
        c.v.restore(str(tmp_path / f"{t}.snap"))
        fly_to(c, END_US, after_restore(t))
    finally:
        c.stop()
    for name, data in _bytes(tmp_path / "c").items():
        rows, ref = _rows(data), _rows(uninterrupted[name])
        assert rows and rows == ref[-len(rows):], name


def test_a_mil_snapshot_starts_a_process_vehicle_in_the_air(tmp_path):
    t = SNAPSHOT_TIMES_US[1]
    mil = MilDriver(SCENARIO)
    fly_to(mil, t, set())
    mil.v.snapshot(str(tmp_path / "mil.snap"))
    fly_to(mil, END_US, after_restore(t))
    sim_ref, fcu_ref = mil.logs()
    pil = PilDriver(SCENARIO, log_dir=str(tmp_path / "pil"))
    try:
        pil.v.restore(str(tmp_path / "mil.snap"))
        assert pil.v.truth()["alt_m"] > 2.0  # in the air at once
        fly_to(pil, END_US, after_restore(t))
    finally:
        pil.stop()
    sim, fcu = pil.logs()
    n = len(sim["t_us"])
    assert n == (END_US - t) // 4000
    for ref, got in ((sim_ref, sim), (fcu_ref, fcu)):
        for col in got:
            assert ref[col][-n:].tobytes() == got[col].tobytes(), col


def test_reset_and_bad_files_leave_the_vehicle_as_it_was(tmp_path):
    d = PilDriver(SCENARIO, log_dir=str(tmp_path / "logs"))
    v = d.v
    try:
        fly_to(d, 4_000_000, set())
        good = open(v.snapshot(), "rb").read()
        meta, parts = snap.unpack(good)
        other = MilVehicle("seed001", seed=4)
        other.run_to(8000)
        bad = {
            "another airframe": (other.snapshot(), "taken with airframe 'seed001', this vehicle flies 'luukkonen'"),
            "another format": (good.replace(f'"format": {snap.FORMAT_VERSION}'.encode(), b'"format": 98', 1), "format version 98"),
            "truncated": (good[:-1000], "truncated"),
            "foreign": (b"GIF89a" + bytes(500), "not an fcuemu snapshot"),
        }
        truth = v.truth()
        for what, (data, words) in bad.items():
            path = tmp_path / f"{what}.snap"
            path.write_bytes(data)
            with pytest.raises(snap.SnapshotError, match=words):  # checked by the client first
                v.restore(str(path))
            # The same file straight into a slot: the vehicle itself refuses it, in one line.
            snap_dir = v.spec.snapshot_dir
            (tmp_path / "x").write_bytes(data)
            os.replace(tmp_path / "x", snap.slot_path(snap_dir, 7))
            with pytest.raises(VehicleError) as e:
                v.restore(7)
            assert words in str(e.value) and "\n" not in str(e.value), str(e.value)
            assert v.truth() == truth and v.request("SYSTEM_TIME").time_boot_ms == 4000 - 4, what
        # A snapshot whose airframe has the right name but other values: only the sim can tell.
        forged = snap.pack({**meta, "airframe_digest": "0" * 16}, parts)
        open(snap.slot_path(v.spec.snapshot_dir, 8), "wb").write(forged)
        with pytest.raises(VehicleError, match="the airframe file changed"):
            v.restore(8)
        assert v.truth() == truth
        v.step(10)  # still flying on
        v.reset()
        assert v.time_us == 0 and not v.status()["armed"]
        assert v.truth()["alt_m"] == pytest.approx(0.0, abs=0.05)
        fly_to(d, 2_000_000, set())  # and it flies the same flight again
        assert v.status()["armed"]
    finally:
        d.stop()


def test_gcs_snapshot_save_load_reset(vehicle_factory, tmp_path):
    from .test_gcs_cli import gcs, ok, url_of

    v = vehicle_factory(speed=3.0)
    url = url_of(v)
    _, out, _, doc = ok(gcs(url, "snapshot", "save", str(tmp_path / "a.snap"), tmp=tmp_path, json_doc=True,
                            sysid=v.sysid))
    assert doc["slot"] == 0 and doc["time_s"] > 0 and os.path.exists(tmp_path / "a.snap")
    _, out, _ = ok(gcs(url, "snapshot", "load", str(tmp_path / "a.snap"), tmp=tmp_path, sysid=v.sysid))
    assert out.startswith(f"restored t = {doc['time_s']:.3f} s (paused)")
    (tmp_path / "bad.snap").write_bytes(b"not a snapshot")
    rc, out, err = gcs(url, "snapshot", "load", str(tmp_path / "bad.snap"), tmp=tmp_path, sysid=v.sysid)
    assert rc == 5 and "not an fcuemu snapshot" in err and len(err.strip().splitlines()) == 1
    MilVehicle("seed001").snapshot(str(tmp_path / "other.snap"))
    rc, out, err = gcs(url, "snapshot", "load", str(tmp_path / "other.snap"), tmp=tmp_path, sysid=v.sysid)
    assert rc == 1 and "seed001" in err, err
    _, out, _ = ok(gcs(url, "snapshot", "reset", tmp=tmp_path, sysid=v.sysid))
    assert out.startswith("reset to the start (t = 0.000 s, paused)")
