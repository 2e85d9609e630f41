"""Strict document checks: the file, the key path, what is allowed and a close match in one line."""

import pytest

from fcuemu.iolib import schema as s

SCHEMA = s.Table({
    "duration_s": s.Num(0, lo_open=True), "home": s.Vec(3), "noise": s.Bool(), "mode": s.Str(("pil", "mil")),
    "params": s.Table({}, extra=s.Num()),
    "events": s.List(s.Tagged("action", {"arm": s.Table({"force": s.Bool()}),
                                         "takeoff": s.Table({"alt_m": s.Num(0, lo_open=True)})},
                              common={"t": s.Num(0)}, common_required=("t",))),
}, required=("duration_s",))


@pytest.mark.parametrize("doc,message", [
    ({"duration_s": "abc"}, "f.toml: duration_s: must be a number > 0 (got 'abc')"),
    ({"duration_s": -1}, "f.toml: duration_s: must be a number > 0 (got -1)"),
    ({"duration_s": 1, "home": 5}, "f.toml: home: must be a list of 3 numbers (got 5)"),
    ({"duration_s": 1, "noise": "false"}, "f.toml: noise: must be true or false (got 'false')"),
    ({"duration_s": 1, "mode": "sil"}, "f.toml: mode: unknown mode 'sil' (did you mean 'pil'?) (one of 'pil', 'mil')"),
    ({"duration_s": 1, "duraton_s": 2}, "f.toml: duraton_s: unknown key (allowed: duration_s, events, home, mode, "
                                        "noise, params; did you mean 'duration_s'?)"),
    ({}, "f.toml: duration_s: missing (required: duration_s)"),
    ({"duration_s": 1, "params": {"X": "y"}}, "f.toml: params.X: must be a number (got 'y')"),
    ({"duration_s": 1, "events": [{"t": 1, "action": "takeoff", "alt_mm": 5}]},
     "f.toml: events[0].alt_mm: unknown key (allowed: action, alt_m, t; did you mean 'alt_m'?)"),
    ({"duration_s": 1, "events": [{"t": 1, "action": "tekeoff"}]},
     "f.toml: events[0].action: unknown action 'tekeoff' (did you mean 'takeoff'?) (one of arm, takeoff)"),
    ({"duration_s": 1, "events": [{"action": "arm"}]}, "f.toml: events[0].t: missing"),
    ({"duration_s": 1, "events": [{"t": 1, "action": "arm", "force": 1}]}, "events[0].force: must be true or false"),
])
def test_one_line_names_the_file_the_key_and_what_is_allowed(doc, message):
    with pytest.raises(s.SchemaError) as e:
        s.check(doc, SCHEMA, "f.toml")
    assert message in str(e.value) and "\n" not in str(e.value)


def test_a_good_document_comes_back_as_it_was():
    doc = {"duration_s": 2, "home": [1, 2.5, 3], "params": {"A": 1}, "events": [{"t": 0, "action": "arm"}]}
    assert s.check(doc, SCHEMA, "f.toml") == doc
