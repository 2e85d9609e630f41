"""`fcuemu view` on a real vehicle: live beside a lockstep flight, and from the logs it wrote.

One flight (a SimVehicle flying a two-item mission) serves every test: the live link and its
Rerun output follow it while it is stepped, the viewer process that `fcuemu sitl --view`
starts watches it run freely, and its log dir is rendered and replayed afterwards.
"""

import collections
import math
import re
import subprocess
import time

import numpy as np
import pytest

from fcuemu.tools.launcher import ProcessGroup
from fcuemu.tools.vehicle import SimVehicle, m
from fcuemu.tools.view import attach
from fcuemu.tools.view.live import LiveLink
from fcuemu.tools.view.logdir import load, rotors_of
from fcuemu.tools.view.snapshot import render

EARTH_R = 6378137.0


def _ll(home, n_m, e_m):
    lat = home[0] + math.degrees(n_m / EARTH_R)
    lon = home[1] + math.degrees(e_m / (EARTH_R * math.cos(math.radians(home[0]))))
    return int(round(lat * 1e7)), int(round(lon * 1e7))


def _until(cond, wall_s=15.0):
    deadline = time.monotonic() + wall_s
    while not cond():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def _rrd(path):
    """entity path -> (rows, [record batches]) of a Rerun recording file, read by rerun itself."""
    import rerun.chunk as chunk

    out = collections.defaultdict(lambda: [0, []])
    for c in chunk.RrdReader(str(path)).stream():
        out[c.entity_path][0] += c.num_rows
        out[c.entity_path][1].append(c.to_record_batch())
    return out


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    rr = pytest.importorskip("rerun", reason="the `view` extra (rerun-sdk) is not installed")
    from fcuemu.tools.view.rerun_view import LivePublisher

    d = tmp_path_factory.mktemp("view")
    out = {"dir": d, "log": str(d / "log"), "samples": []}
    group = ProcessGroup()
    with SimVehicle(seed=3, log_dir=out["log"], mavlink=["udpin:127.0.0.1:0", "udpin:127.0.0.1:0"],
                    peer_timeout_s=5.0) as v:
        link = LiveLink(f"udpout:127.0.0.1:{v.running.link_port('extra0')}", v.sysid).start()
        try:
            rec = rr.RecordingStream("fcuemu-test")
            rec.save(str(d / "live.rrd"))
            pub = LivePublisher(rec, link, rotors_of("luukkonen"), "luukkonen")
            v.run_for(1.0)
            home = v.spec.home
            v.upload_mission([(0, 6, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, 4.0),
                              (1, 6, m.MAV_CMD_NAV_WAYPOINT, 0, 0, 0, math.nan, *_ll(home, 6.0, 0.0), 4.0)])
            assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_ACCEPTED
            assert v.command(m.MAV_CMD_MISSION_START, 0, 0) == m.MAV_RESULT_ACCEPTED
            for _ in range(10):  # the vehicle paused after each second: the view catches up exactly
                v.run_for(1.0)
                assert _until(lambda: (link.decoder.latest("pos_ned_m") or (0,))[0] >= v.time_s - 0.05), \
                    f"the live view is behind at {v.time_s} s"
                newest = link.decoder.latest("pos_ned_m")  # (a newer one may still arrive while it draws)
                drew = pub.frame()
                out["samples"].append((v.time_s, drew, newest, v.estimate()["pos_ned_m"], dict(pub.last)))
            out["mission"] = _until(lambda: len(link.decoder.mission_items()) == 2, 10.0) and \
                link.decoder.mission_items()
            rec.flush()
            rec.disconnect()
            # The viewer process as `fcuemu sitl --view` starts it, here writing a picture of what it saw
            # while the vehicle runs as fast as it can.
            out["stepped_to_s"] = v.time_s
            png = d / "child.png"
            group.spawn("view", attach.view_argv(v.running, "extra1", "window")
                        + ["--snapshot", str(png), "--duration", "3", "--wait", "60"], stdout_lines=True)
            v.resume()
            child = group.children["view"]
            child.proc.wait(timeout=120)
            v.pause()
            out["child"] = (child.proc.returncode, "".join(child.lines), png, v.time_s)
        finally:
            group.stop()
            link.close()
    return out


def test_the_live_view_follows_the_lockstep_vehicle_as_it_climbs(flown):
    samples = flown["samples"]
    assert all(drew for _, drew, *_ in samples)  # every second of vehicle time brought a new frame
    for t_s, _, (live_t, _pos), est_pos, drawn in samples:
        assert abs(live_t - t_s) < 0.05 and t_s >= drawn["t_s"] >= live_t  # it drew the newest state it had
        # the vehicle's own estimate, as drawn: the newest LOCAL_POSITION_NED is up to one stream period
        # older than the vehicle's time (< 0.05 s, at no more than 5 m/s)
        assert np.allclose(drawn["pos_ned_m"], est_pos, atol=0.05 + 5.0 * abs(drawn["t_s"] - t_s))
    ups = [-p[2] for _, _, (_, p), _, _ in samples]
    assert ups[0] < 1.5 and max(ups) > 3.5  # it climbed to the takeoff altitude ...
    assert ups.index(max(ups)) > 0 and all(b > a - 0.3 for a, b in zip(ups[:4], ups[1:5]))  # ... in the view
    norths = [p[0] for _, _, (_, p), _, _ in samples]
    assert norths[-1] > 4.0  # and flew on towards the waypoint 6 m north


def test_the_live_view_downloads_the_mission(flown):
    takeoff, wp = flown["mission"]
    assert takeoff.label == "0 TAKEOFF" and wp.label == "1 WP"
    assert np.allclose(wp.ned_m, (6.0, 0.0, -4.0), atol=1.0)  # in the vehicle's local frame (home offset)


def test_the_live_recording_holds_the_vehicle_and_the_plots(flown):
    import pyarrow as pa

    rrd = _rrd(flown["dir"] / "live.rrd")
    assert {"/world/vehicle", "/world/trail", "/world/mission", "/world/home", "/world/vehicle/arms",
            "/plots/position/D", "/plots/attitude/roll", "/plots/battery/voltage_V"} <= set(rrd)
    rows, batches = rrd["/world/vehicle"]
    assert rows == 10
    translation = pa.concat_tables([pa.Table.from_batches([b]) for b in batches])["Transform3D:translation"]
    downs = [row[0][2] for row in translation.to_pylist()]
    assert downs[-1] < downs[0] - 2.5  # the drawn vehicle went up


def test_the_viewer_process_watches_a_free_running_vehicle(flown):
    rc, stdout, png, end_s = flown["child"]
    assert rc == 0, stdout
    t_s = float(re.search(r"at t = ([0-9.]+) s", stdout).group(1))
    assert flown["stepped_to_s"] < t_s <= end_s  # the latest state it saw, from the running vehicle
    assert png.stat().st_size > 10_000


def test_a_recorded_flight_renders(flown, tmp_path):
    flight = load(flown["log"])
    t0, t1 = flight.t_range_s()
    assert t1 > 10.0 and {m.label for m in flight.mission} == {"0 TAKEOFF", "1 WP"}
    import matplotlib.image as mpimg

    early = render(flight, str(tmp_path / "early.png"), 2.0)
    late = render(flight, str(tmp_path / "late.png"), 10.0)
    img = mpimg.imread(str(tmp_path / "late.png"))[:, :, :3]
    assert np.mean(np.any(img < 0.9, axis=2)) > 0.03
    moved = np.hypot(*np.subtract(late["vehicle_top_px"], early["vehicle_top_px"]))
    assert moved > 20 and late["vehicle_top_px"][1] < early["vehicle_top_px"][1]  # north: up the picture
    for info, name in ((early, "early.png"), (late, "late.png")):
        im = mpimg.imread(str(tmp_path / name))[:, :, :3]
        x, y = (int(round(c)) for c in info["vehicle_top_px"])
        assert np.sum(np.all(im[y - 5:y + 6, x - 5:x + 6] < 0.35, axis=2)) >= 4  # its arms are there


def test_a_recorded_flight_replays_into_a_rerun_recording(flown, tmp_path):
    out = tmp_path / "replay.rrd"
    p = subprocess.run(["fcuemu", "view", flown["log"], "--save", str(out)], capture_output=True, text=True,
                       timeout=300, stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stderr
    rrd = _rrd(out)
    flight = load(flown["log"])
    assert rrd["/world/vehicle"][0] == len(flight.series["pos_ned_m"].t_s)  # every step's pose
    assert rrd["/plots/rotors/w1_rad_s"][0] == len(flight.series["rotor_rad_s"].t_s) + 1  # + its style
    assert "/world/mission" in rrd and "/log" in rrd
