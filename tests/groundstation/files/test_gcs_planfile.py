"""Mission files: QGroundControl .plan and QGC WPL 110, parsing, writing, round trips, wire encoding."""

import json
import math
import os

import pytest

from fcuemu.groundstation.files import planfile
from fcuemu.groundstation.files.planfile import Mission, MissionItem, PlanError

DATA = os.path.join(os.path.dirname(os.path.dirname(__file__)), "data")
PLAN = os.path.join(DATA, "square.plan")
WPL = os.path.join(DATA, "triangle.waypoints")


def test_gcs_plan_parse_fixture():
    m = planfile.load(PLAN)
    assert [it.command for it in m.items] == [22, 178, 16, 16, 20]
    assert m.home == (47.397742, 8.545594, 488.0)
    to = m.items[0]
    assert to.frame == 3 and to.z == 6 and math.isnan(to.param4)  # null -> NaN
    assert m.items[3].param1 == 1 and m.items[3].x == 47.397832 and m.items[3].y == 8.545727


def test_gcs_wpl_parse_fixture_skips_home_line():
    m = planfile.load(WPL)
    assert m.home == (47.397742, 8.545594, 488.0)
    assert [it.command for it in m.items] == [22, 16, 16, 21]
    assert m.items[2].param1 == 2 and m.items[2].param4 == 90 and m.items[2].z == 7.5
    assert math.isnan(m.items[1].param4)


@pytest.mark.parametrize("src", [PLAN, WPL])
@pytest.mark.parametrize("fmt", ["plan", "wpl"])
def test_gcs_plan_and_wpl_round_trips(src, fmt, tmp_path):
    m = planfile.load(src)
    out = tmp_path / ("m.plan" if fmt == "plan" else "m.waypoints")
    planfile.save(m, str(out))
    back = planfile.load(str(out))
    assert back.same_items(m)
    assert back.home == pytest.approx(m.home)
    # writing again gives the same bytes (stable output)
    planfile.save(back, str(tmp_path / ("again." + ("plan" if fmt == "plan" else "waypoints"))))
    assert (tmp_path / ("again." + ("plan" if fmt == "plan" else "waypoints"))).read_text() == out.read_text()


def test_gcs_plan_written_is_what_qgroundcontrol_expects():
    m = planfile.load(WPL)
    doc = json.loads(planfile.write_plan(m))
    assert doc["fileType"] == "Plan" and doc["version"] == 1 and doc["mission"]["version"] == 2
    assert doc["mission"]["firmwareType"] == 12 and doc["mission"]["plannedHomePosition"] == [47.397742, 8.545594, 488]
    it = doc["mission"]["items"][1]
    assert it["type"] == "SimpleItem" and it["params"][3] is None and it["doJumpId"] == 2
    assert it["AltitudeMode"] == 1 and it["Altitude"] == 5


def test_gcs_wpl_written_has_home_line_and_tabs():
    text = planfile.write_wpl(planfile.load(PLAN))
    lines = text.splitlines()
    assert lines[0] == "QGC WPL 110"
    assert lines[1].split("\t")[:4] == ["0", "1", "0", "16"]  # planned home, AMSL frame
    assert lines[2].split("\t") == ["1", "0", "3", "22", "0", "0", "0", "nan", "47.397742", "8.545594", "6", "1"]
    assert len(lines) == 2 + 5


def test_gcs_do_jump_ids_translate_both_ways(tmp_path):
    doc = json.loads(open(PLAN).read())
    doc["mission"]["items"].append({"autoContinue": True, "command": 177, "doJumpId": 6, "frame": 2,
                                    "params": [3, 2, 0, 0, 0, 0, 0], "type": "SimpleItem"})
    m = planfile.parse_plan(json.dumps(doc))
    assert m.items[-1].param1 == 2.0  # doJumpId 3 is the vehicle's seq 2
    again = planfile.parse_plan(planfile.write_plan(m))
    assert again.items[-1].param1 == 2.0
    wpl = planfile.parse_wpl(planfile.write_wpl(m))
    assert wpl.items[-1].param1 == 2.0
    doc["mission"]["items"][-1]["params"][0] = 42
    with pytest.raises(PlanError, match="doJumpId 42"):
        planfile.parse_plan(json.dumps(doc))


def test_gcs_complex_items_are_flattened():
    doc = json.loads(open(PLAN).read())
    sub = [{"autoContinue": True, "command": 16, "doJumpId": 10 + k, "frame": 3,
            "params": [0, 0, 0, None, 47.3978 + k * 1e-5, 8.5456, 20], "type": "SimpleItem"} for k in range(3)]
    doc["mission"]["items"].insert(2, {"type": "ComplexItem", "complexItemType": "survey",
                                       "TransectStyleComplexItem": {"Items": sub}})
    m = planfile.parse_plan(json.dumps(doc))
    assert len(m.items) == 5 + 3 and [it.z for it in m.items[2:5]] == [20, 20, 20]
    doc["mission"]["items"][2] = {"type": "ComplexItem", "complexItemType": "StructureScan"}
    with pytest.raises(PlanError, match="StructureScan"):
        planfile.parse_plan(json.dumps(doc))


@pytest.mark.parametrize("text,msg", [
    ("{nope", "not valid JSON"),
    ('{"fileType": "Fence"}', "not a QGroundControl plan"),
    ('{"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "command": 16, "params": [1, 2]}]}}',
     "list of 7"),
    ('{"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", "command": 16, '
     '"params": [0, 0, 0, 0, "x", 0, 0]}]}}', "expected a number"),
    ("QGC WPL 120\n", "not supported"),
    ("hello\n", "neither"),
    ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\n", "12 fields"),
    ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n2\t0\t3\t16\t0\t0\t0\t0\t1\t2\t3\t1\n", "index 2, expected 1"),
    ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\tx\t3\t1\n", "not a number"),
])
def test_gcs_plan_errors_say_what_is_wrong(text, msg):
    with pytest.raises(PlanError, match=msg):
        planfile.parse(text, "f")


def test_gcs_wire_encoding_per_frame():
    g = MissionItem(16, 3, 0, 0, 0, math.nan, 47.3977421, 8.5455942, 10)
    assert g.wire_xy() == (473977421, 85455942)
    back = MissionItem.from_wire(3, 16, 0, 0, 0, math.nan, 473977421, 85455942, 10)
    assert back.same_as(g) and back.x == 47.3977421
    local = MissionItem(16, 1, x=12.3456, y=-7.5, z=-3)  # MAV_FRAME_LOCAL_NED: metres x 1e4
    assert local.wire_xy() == (123456, -75000)
    assert MissionItem.from_wire(1, 16, 0, 0, 0, 0, 123456, -75000, -3).same_as(local)
    mission_frame = MissionItem(178, 2, 1, 4, -1, 0, math.nan, 0, 0)  # NaN x travels as 0
    assert mission_frame.wire_xy() == (0, 0)
    assert MissionItem.from_wire(2, 178, 1, 4, -1, 0, 0, 0, 0).same_as(mission_frame)
    assert not MissionItem.from_wire(3, 16, 0, 0, 0, 0, 473977431, 85455942, 10).same_as(
        MissionItem(16, 3, 0, 0, 0, 0, 47.3977421, 8.5455942, 10))  # 1e-6 deg (11 cm) apart


def test_gcs_empty_mission_files():
    assert len(planfile.parse_wpl("QGC WPL 110\n")) == 0
    m = planfile.parse_plan(planfile.write_plan(Mission([])))
    assert m.items == []
