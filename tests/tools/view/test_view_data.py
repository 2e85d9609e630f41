"""The viewer's data side: a log dir and a tlog read into a Flight, the scene's frames, errors."""

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from fcuemu.tools.view import scene
from fcuemu.tools.view.flight import ViewInputError, quat_to_euler
from fcuemu.tools.view.logdir import load
from fcuemu.tools.view.mavdecode import TelemetryDecoder

from .flights import HOME, ll_e7, write_log_dir


@pytest.fixture(scope="module")
def log_dir(tmp_path_factory):
    return write_log_dir(str(tmp_path_factory.mktemp("view") / "log"))


def test_a_log_dir_gives_the_vehicle_its_setpoints_mission_fence_and_battery(log_dir):
    f = load(log_dir)
    assert f.t_range_s() == (0.0, 20.0)
    pos = f.series["pos_ned_m"]
    assert np.allclose(pos.at(10.0), [10.0, 0.0, -5.0]) and np.allclose(pos.at(20.0), [10.0, 10.0, -5.0])
    assert np.allclose(f.series["pos_sp_ned_m"].at(0.0), [1.0, 0.0, -1.0])
    assert f.series["rotor_rad_s"].values.shape == (5001, 4)
    assert f.airframe == "luukkonen" and [r.spin for r in f.rotors] == [1, 1, -1, -1]  # quad + CCW, CCW, CW, CW
    # Mission items in the local frame: takeoff above home, waypoints 10 m north / east, RTL at home.
    places = {m.label: m.ned_m for m in f.mission}
    assert set(places) == {"0 TAKEOFF", "1 WP", "2 WP", "3 RTL"}
    assert np.allclose(places["0 TAKEOFF"], (0, 0, -5), atol=1e-6)
    assert np.allclose(places["1 WP"], (10, 0, -5), atol=0.02)
    assert np.allclose(places["2 WP"], (10, 10, -5), atol=0.02)
    assert np.allclose(places["3 RTL"], (0, 0, 0), atol=1e-6)
    (fence,) = f.regions
    assert fence.kind == "fence-inclusion"
    assert np.allclose(fence.polygon_ne_m, [(-5, -5), (15, -5), (15, 15), (-5, 15)], atol=0.02)
    assert f.series["battery_v"].at(10.0) == pytest.approx(12.5)
    assert f.series["battery_pct"].at(10.0) == pytest.approx(90)
    assert f.messages == [(1.0, 6, "Takeoff detected")]


def _decoded(*pairs):
    d = TelemetryDecoder()
    for (sysid, compid), msg in pairs:
        mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        (parsed,) = mavlink.MAVLink(None).parse_buffer(msg.pack(mav))
        d.handle(parsed)
    return d


def test_the_decoder_follows_one_autopilot_and_keeps_only_accepted_transfers():
    hb = mavlink.MAVLink_heartbeat_message(2, 12, 128, 0, 4, 3)  # quadrotor, PX4, armed
    gcs_hb = mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)
    lp = mavlink.MAVLink_local_position_ned_message(1500, 1.0, 2.0, -3.0, 0, 0, 0)
    other = mavlink.MAVLink_local_position_ned_message(1600, 9.0, 9.0, -9.0, 0, 0, 0)
    target = mavlink.MAVLink_position_target_local_ned_message(1500, 1, 0b111, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0)
    d = _decoded(((255, 190), gcs_hb), ((1, 1), hb), ((1, 1), lp), ((7, 1), other), ((1, 1), target),
                 ((250, 191), mavlink.MAVLink_mission_count_message(1, 1, 1, 0)),
                 ((250, 191), mavlink.MAVLink_mission_item_int_message(1, 1, 0, 6, 16, 0, 1, 0, 0, 0, 0,
                                                                       *ll_e7(5, 0), 3.0, 0)),
                 ((1, 1), mavlink.MAVLink_mission_ack_message(250, 191, 5, 0)))  # refused: not kept
    assert d.sysid == 1
    f = d.flight()
    assert f.series["pos_ned_m"].values.tolist() == [[1.0, 2.0, -3.0]]  # system 7 is someone else
    assert f.series["pos_ned_m"].t_s.tolist() == [1.5]
    assert np.all(np.isnan(f.series["pos_sp_ned_m"].values))  # position ignored by its type mask
    assert f.series["armed"].values.tolist() == [1.0]
    assert f.mission == []


def test_the_scene_keeps_ned_and_frd_right_handed_and_the_body_on_its_pose(log_dir):
    f = load(log_dir)
    sc = scene.build(f)
    (frame,) = [i for i in sc.world if i.name == "frame"]
    n, e, d = frame.vectors / sc.scale_m
    assert frame.labels == ("N", "E", "D") and np.allclose(np.cross(n, e), d) and np.allclose(n, (1, 0, 0))
    body = {i.name: i for i in sc.body}
    fwd, right, down = body["axes"].vectors / np.linalg.norm(body["axes"].vectors[0])
    assert body["axes"].labels == ("F", "R", "D") and np.allclose(np.cross(fwd, right), down)
    assert len(body["rotors_ccw"].strips) == 2 and len(body["rotors_cw"].strips) == 2
    nose = body["nose"]
    yaw90 = (math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4))
    tip = scene.to_world(nose, (1.0, 2.0, -3.0), yaw90).strips[0][1]
    assert np.allclose(tip - (1.0, 2.0, -3.0), (0.0, nose.strips[0][1][0], 0.0))  # yaw 90: the nose points east
    pitch_up = (math.cos(0.1), 0.0, math.sin(0.1), 0.0)
    tip = scene.to_world(nose, (0, 0, 0), pitch_up).strips[0][1]
    assert tip[0] > 0 and tip[2] < 0  # pitch up: the nose rises (up is -D)
    assert quat_to_euler(np.array([pitch_up]))[0, 1] == pytest.approx(0.2)
    assert sc.scale_m in (1.0, 2.0, 5.0, 10.0) and sc.vehicle_scale >= 1
    names = {i.name for i in sc.world}
    assert {"home", "mission", "mission_lines", "fence-inclusion", "path", "scale"} <= names
    at_end = {i.name: i for i in scene.instant(f, 20.0)}
    assert np.allclose(at_end["arms"].strips[0][0], (10.0, 10.0, -5.0))  # the body at the vehicle
    assert len(at_end["trail"].strips[0]) == 5001


@pytest.mark.parametrize("make, expected", [
    (lambda p: p, "no fcu_steps.bin, sim_states.bin or fcu.tlog in it"),
    (lambda p: (p / "fcu_steps.bin").write_bytes(b"garbage\n" + b"\0" * 64) and p, "unreadable step log"),
    (lambda p: (p / "fcu_steps.bin").write_text('{"format": "something-else", "columns": []}\n') and p,
     "unreadable step log"),
    (lambda p: p / "missing", "no such file or directory"),
    (lambda p: (p / "notes.txt").write_text("x") and p / "notes.txt", "not a log dir or a .tlog"),
])
def test_a_bad_log_names_the_file_and_what_is_wrong(tmp_path, make, expected):
    target = make(tmp_path)
    with pytest.raises(ViewInputError, match=expected) as e:
        load(str(target)).t_range_s()
    assert str(target) in str(e.value) or str(tmp_path) in str(e.value)


def test_a_step_log_with_a_header_only_and_a_tlog_without_a_vehicle(tmp_path):
    write_log_dir(str(tmp_path / "a"), duration_s=0.0)
    (tmp_path / "a" / "sim_states.bin").unlink()
    header = (tmp_path / "a" / "fcu_steps.bin").read_bytes().split(b"\n", 1)[0] + b"\n"
    (tmp_path / "a" / "fcu_steps.bin").write_bytes(header)
    with pytest.raises(ViewInputError, match="fcu_steps.bin: no rows in it"):
        load(str(tmp_path / "a"))
    (tmp_path / "b.tlog").write_bytes(b"")
    with pytest.raises(ViewInputError, match="no LOCAL_POSITION_NED from an autopilot"):
        load(str(tmp_path / "b.tlog"))


def test_home_from_the_plant_when_there_is_no_tlog(tmp_path):
    write_log_dir(str(tmp_path), duration_s=1.0)
    (tmp_path / "fcu.tlog").unlink()
    f = load(str(tmp_path))
    assert f.home_lla == HOME and f.home_ned_m == (0.0, 0.0, 0.0) and f.mission == []
