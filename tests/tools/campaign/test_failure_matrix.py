"""The failure matrix (tools/campaign/builtin/failures-*.toml): every applied (unit, type) pair injected
in hover and on a mission leg, each reaction asserted (mode, armed or terminated, no fly-away); MIL."""

import os
import subprocess
import sys

import pytest

from fcuemu.iolib.wire import SIM_FAILURES
from fcuemu.tools.campaign.spec import load
from fcuemu.iolib.wire import FAILURE_TYPES, FAILURE_UNITS

BUILTIN = os.path.join(os.path.dirname(load.__code__.co_filename), "builtin")


@pytest.mark.parametrize("name", ["failures-hover", "failures-mission"])
def test_the_matrix_covers_every_pair_the_sim_applies(name):
    c = load(os.path.join(BUILTIN, f"{name}.toml"))
    pairs = set()
    for rs in c.expand():
        ev = {k.split(".")[-1]: v for k, v in rs.varied.items() if k.startswith("events.")}
        pairs.add((FAILURE_UNITS[ev["unit"]], FAILURE_TYPES[ev["type"]]))
    assert pairs == set(SIM_FAILURES)


@pytest.mark.parametrize("name", ["failures-hover", "failures-mission"])
def test_every_failure_gets_its_reaction(name, tmp_path):
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "campaign", os.path.join(BUILTIN, f"{name}.toml"),
                        "--jobs", "1", "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "pass 18, fail 0, error 0" in p.stdout + p.stderr
