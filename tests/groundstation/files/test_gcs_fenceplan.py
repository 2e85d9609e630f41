"""A .plan file's geoFence and rallyPoints sections <-> fence and rally items (QGC's layout)."""

import json

import pytest

from fcuemu.groundstation.files import fenceplan
from fcuemu.groundstation.files.planfile import PlanError

PLAN = {"fileType": "Plan", "version": 1,
        "geoFence": {"version": 2,
                     "polygons": [{"inclusion": True, "version": 1,
                                   "polygon": [[47.0, 8.0], [47.0, 8.001], [47.001, 8.001]]},
                                  {"inclusion": False, "version": 1,
                                   "polygon": [[47.0004, 8.0004], [47.0004, 8.0005], [47.0005, 8.0005],
                                               [47.0005, 8.0004]]}],
                     "circles": [{"inclusion": True, "version": 1, "circle": {"center": [47.0, 8.0], "radius": 90}}]},
        "rallyPoints": {"version": 2, "points": [[47.0002, 8.0002, 12.5]]}}


def test_sections_become_items_as_qgc_sends_them_and_come_back(tmp_path):
    path = tmp_path / "a.plan"
    path.write_text(json.dumps(PLAN))
    fence, rally = fenceplan.load(str(path))
    assert [it.command for it in fence] == [5001] * 3 + [5002] * 4 + [5003]
    assert [it.param1 for it in fence] == [3.0] * 3 + [4.0] * 4 + [90.0]
    assert rally[0].command == 5100 and rally[0].frame == 3 and rally[0].z == 12.5
    section = fenceplan.fence_section(fence)
    assert [p["polygon"] for p in section["polygons"]] == [p["polygon"] for p in PLAN["geoFence"]["polygons"]]
    assert section["circles"][0]["circle"] == {"center": [47.0, 8.0], "radius": 90.0}
    out = tmp_path / "b.plan"
    fenceplan.write(str(out), fence=fence, rally=rally)
    again_fence, again_rally = fenceplan.load(str(out))
    assert again_fence == fence and again_rally == rally


@pytest.mark.parametrize("section, text", [
    ({"geoFence": {"polygons": [{"polygon": [[47.0, 8.0], [47.1, 8.0]]}]}}, "3 or more"),
    ({"geoFence": {"polygons": [{"polygon": [[47.0, 8.0], [47.1, 8.0], [95.0, 8.0]]}]}}, "out of range"),
    ({"geoFence": {"circles": [{"circle": {"center": [47.0, 8.0], "radius": -1}}]}}, "positive"),
    ({"geoFence": {"circles": [{"inclusion": True}]}}, "circle"),
    ({"rallyPoints": {"points": [[47.0, 8.0, "high"]]}}, "altitude"),
    ({"rallyPoints": {"points": [["a", 8.0]]}}, "latitude"),
])
def test_bad_sections_name_the_field(tmp_path, section, text):
    path = tmp_path / "bad.plan"
    path.write_text(json.dumps({"fileType": "Plan", **section}))
    with pytest.raises(PlanError, match=text):
        fenceplan.load(str(path))


def test_not_a_plan_file(tmp_path):
    path = tmp_path / "x.plan"
    path.write_text("{}")
    with pytest.raises(PlanError, match="not a QGroundControl .plan file"):
        fenceplan.load(str(path))
    with pytest.raises(PlanError, match="No such file"):
        fenceplan.load(str(tmp_path / "missing.plan"))
