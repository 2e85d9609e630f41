"""`gcs wait` conditions: parsing and evaluation on vehicle snapshots."""

import pytest

from fcuemu.groundstation.protocols.conditions import ConditionError, all_hold, parse, parse_all

SNAP = {"mode": "AUTO.LOITER", "armed": True, "disarmed": False, "landed": False, "in_air": True, "alt": 9.7,
        "battery_pct": 81.0, "landed_state": "IN_AIR", "mission_done": False, "gps_fix": 3}


@pytest.mark.parametrize("text,expected", [
    ("mode=AUTO.LOITER", True), ("mode==AUTO.LOITER", True), ("mode=hold", True), ("mode!=AUTO.RTL", True),
    ("mode=AUTO.LAND", False), ("alt>9.5", True), ("alt > 9.5", True), ("alt>=9.7", True), ("alt<9.5", False),
    ("altitude>9", True), ("landed", False), ("!landed", True), ("not landed", True), ("in_air", True),
    ("armed", True), ("disarmed", False), ("battery<=81", True), ("battery<50", False), ("armed=true", True),
    ("landed_state=in_air", True), ("gps_fix>=3", True), ("mission_done", False),
])
def test_gcs_condition_evaluation(text, expected):
    assert parse(text).evaluate(SNAP) is expected


def test_gcs_condition_unknown_value_is_false_not_error():
    assert parse("alt>1").evaluate({}) is False
    assert parse("!landed").evaluate({}) is False  # unknown is never "true"


@pytest.mark.parametrize("text,msg", [
    ("alt", "compare it"), ("mode", "compare it"), ("speedy>3", "unknown condition variable"),
    ("alt>high", "not a number"), ("mode>AUTO.LOITER", "use = or !="), ("mode=WARP", "unknown flight mode"),
    ("armed=maybe", "true/false"), ("!alt>3", "only goes with a bare boolean"), ("", "cannot parse"),
    ("alt>>3", "not a number"),
])
def test_gcs_condition_errors(text, msg):
    with pytest.raises(ConditionError, match=msg):
        parse(text)


def test_gcs_conditions_are_anded_also_inside_one_argument():
    conds = parse_all(["mode=AUTO.LOITER and alt>9.5", "armed,in_air"])
    assert [c.text for c in conds] == ["mode=AUTO.LOITER", "alt>9.5", "armed", "in_air"]
    assert all_hold(conds, SNAP)
    assert not all_hold(conds + [parse("landed")], SNAP)
    with pytest.raises(ConditionError):
        parse_all([" "])


def test_gcs_condition_describe_shows_current_value():
    assert parse("alt>10").describe(SNAP) == "alt>10 (now alt=9.70)"
