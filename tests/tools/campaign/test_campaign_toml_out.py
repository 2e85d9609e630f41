"""The TOML writer reads back to the same document: every built-in scenario and stock airframe."""

from __future__ import annotations

import glob
import math
import os
import tomllib

import pytest

from fcuemu.sim.airframe import AIRFRAME_DIR
from fcuemu.tools.campaign import toml_out
from fcuemu.tools.scenario.format import BUILTIN_DIR

FILES = sorted(glob.glob(os.path.join(BUILTIN_DIR, "*.toml")) + glob.glob(os.path.join(AIRFRAME_DIR, "*.toml")))


@pytest.mark.parametrize("path", FILES, ids=os.path.basename)
def test_round_trip(path):
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    assert tomllib.loads(toml_out.dumps(doc)) == doc


def test_odd_values():
    doc = {"a b": "quote \" and \\ and\nnewline é", "f": [0.1, 1e-05, -0.0, 1e300], "t": True,
           "inf": math.inf, "ninf": -math.inf, "nested": {"x": {"y": [{"p": 1}, {"q": [1, 2]}]}},
           "aot": [{"k": 1, "sub": {"z": 2}}, {"k": 2}], "empty": {}}
    back = tomllib.loads(toml_out.dumps(doc))
    assert back == doc
    assert math.isnan(tomllib.loads(toml_out.dumps({"n": math.nan}))["n"])
    with pytest.raises(TypeError):
        toml_out.dumps({"bad": object()})
