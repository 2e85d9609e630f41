"""A campaign fanned out of one snapshot: every run starts from the same in-flight state, the
snapshot's contents are part of each run id, and what the snapshot owns cannot be varied."""

from __future__ import annotations

import tempfile

import pytest

from fcuemu.tools.campaign import execute, spec
from fcuemu.tools.mil import MilVehicle
from fcuemu.tools.vehicle import m

SCENARIO = """name = "land-in-wind"
start_from = "up.fcuemu-snapshot"
duration_s = 6.0
[[events]]
t = 0.0
action = "land"
[[assert]]
name = "descending"
signal = "alt"
after_s = 5.5
max = 2.0
"""
CAMPAIGN = """name = "fanout"
scenario = "land.toml"
runs = 3
seed = 5
mode = "mil"
[vary]
wind.speed_m_s = {{ uniform = [0.0, 2.0] }}
{extra}
"""


def _snapshot(path, seed=1):
    v = MilVehicle(seed=seed)
    v.run_to(1_000_000)
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0 and v.command(m.MAV_CMD_NAV_TAKEOFF) == 0
    v.run_to(6_000_000)
    v.snapshot(str(path))


@pytest.fixture
def campaign_dir(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    _snapshot(tmp_path / "up.fcuemu-snapshot")
    (tmp_path / "land.toml").write_text(SCENARIO)
    yield tmp_path
    execute.shutdown()


def _load(d, extra=""):
    (d / "c.toml").write_text(CAMPAIGN.format(extra=extra))
    return spec.load(str(d / "c.toml"))


def test_runs_start_from_the_snapshot_and_its_contents_are_in_the_run_ids(campaign_dir):
    c = _load(campaign_dir)
    runs = c.expand()
    result, _ = execute.run_one(runs[0].spec)
    assert result["status"] == "pass", result
    assert "start_from_sha256" in runs[0].spec
    _snapshot(campaign_dir / "up.fcuemu-snapshot", seed=2)  # another in-flight state, same file name
    assert [r.run_id for r in _load(campaign_dir).expand()] != [r.run_id for r in runs]


def test_what_the_snapshot_owns_cannot_be_varied(campaign_dir):
    with pytest.raises(spec.CampaignError, match="seed come"):
        _load(campaign_dir, "seed = { sequence = 0 }").expand()
