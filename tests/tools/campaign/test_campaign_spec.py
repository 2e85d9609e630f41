"""The campaign format: deterministic expansion, distributions, paths, errors."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap

import pytest

from fcuemu.tools.airframes import fcu_defaults
from fcuemu.tools.campaign import spec
from fcuemu.tools.campaign.spec import CampaignError

FIXTURES = os.path.join(os.path.dirname(__file__), "fixtures")
SEEDS_WIND = os.path.join(FIXTURES, "seeds-wind.toml")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))


def write(tmp_path, text: str, name: str = "c.toml") -> str:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return str(p)


def campaign(tmp_path, body: str, scenario: str = "hover-short.toml"):
    path = os.path.join(FIXTURES, scenario)
    return spec.load(write(tmp_path, f'scenario = "{path}"\n' + textwrap.dedent(body)))


def test_the_fixture_expands_to_200_runs_with_stable_ids_in_a_fresh_interpreter():
    runs = spec.load(SEEDS_WIND).expand()
    assert len(runs) == 200
    assert [r.index for r in runs] == list(range(200))
    assert len({r.run_id for r in runs}) == 200
    assert all(r.run_id.startswith(f"{r.index:05d}-") for r in runs)
    code = ("import json; from fcuemu.tools.campaign import spec; "
            f"print(json.dumps([(r.run_id, r.varied) for r in spec.load({SEEDS_WIND!r}).expand()]))")
    env = dict(os.environ, PYTHONHASHSEED="12345")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env,
                         check=True).stdout
    assert json.loads(out) == [[r.run_id, r.varied] for r in runs]


def test_seed_sequence_and_wind_draws_are_what_the_file_says():
    runs = spec.load(SEEDS_WIND).expand()
    assert [r.spec["scenario"]["seed"] for r in runs[:3]] == [1000, 1001, 1002]
    speeds = [r.varied["wind.speed_m_s"] for r in runs]
    dirs = [r.varied["wind.from_deg"] for r in runs]
    assert min(speeds) >= 0.0 and max(speeds) <= 2.0 and len(set(speeds)) == 200
    assert min(dirs) >= 0.0 and max(dirs) <= 360.0
    for r in runs[:20]:
        n, e, d = r.spec["scenario"]["wind_ned_m_s"]
        assert math.hypot(n, e) == pytest.approx(r.varied["wind.speed_m_s"])
        # the direction the wind blows FROM: a north wind (0 deg) pushes south (negative north)
        frm = math.degrees(math.atan2(-e, -n)) % 360.0
        assert frm == pytest.approx(r.varied["wind.from_deg"] % 360.0, abs=1e-9)
        assert d == 0.0


def test_wind_from_the_north_blows_south(tmp_path):
    c = campaign(tmp_path, """
        [overrides]
        wind.speed_m_s = 2.0
        wind.from_deg = 0.0
    """)
    (r,) = c.expand()
    assert r.spec["scenario"]["wind_ned_m_s"] == pytest.approx([-2.0, 0.0, 0.0])


def test_grid_axes_cross_zip_axes_walk_together_and_random_draws_are_shared_across_grid_points(tmp_path):
    c = campaign(tmp_path, """
        samples = 3
        seed = 5
        [vary]
        params.MPC_XY_P = [0.8, 0.95, 1.1]
        params.MPC_Z_P = { values = [0.9, 1.0], zip = "z" }
        params.MPC_Z_VEL_P_ACC = { values = [3.0, 4.0], zip = "z" }
        gust_std_m_s = { uniform = [0.0, 1.0] }
    """)
    runs = c.expand()
    assert len(c.grid) == 6 and len(runs) == 18
    assert c.grid[0] == {"params.MPC_XY_P": 0.8, "params.MPC_Z_P": 0.9, "params.MPC_Z_VEL_P_ACC": 3.0}
    assert c.grid[1] == {"params.MPC_XY_P": 0.8, "params.MPC_Z_P": 1.0, "params.MPC_Z_VEL_P_ACC": 4.0}
    # index = grid_point * samples + sample; the same sample number gets the same draw everywhere
    for r in runs:
        assert r.index == r.grid_point * 3 + r.sample
        assert r.varied["gust_std_m_s"] == runs[r.sample].varied["gust_std_m_s"]
        assert r.spec["scenario"]["params"]["MPC_XY_P"] == c.grid[r.grid_point]["params.MPC_XY_P"]
    assert len({runs[s].varied["gust_std_m_s"] for s in range(3)}) == 3


def test_adding_an_axis_leaves_the_other_axes_draws_alone(tmp_path):
    a = campaign(tmp_path, """
        runs = 10
        [vary]
        gust_std_m_s = { uniform = [0.0, 1.0] }
    """)
    b = campaign(tmp_path, """
        runs = 10
        [vary]
        gust_std_m_s = { uniform = [0.0, 1.0] }
        seed = { randint = [0, 1000000] }
    """)
    assert [r.varied["gust_std_m_s"] for r in a.expand()] == [r.varied["gust_std_m_s"] for r in b.expand()]


def test_every_distribution_stays_in_its_bounds(tmp_path):
    c = campaign(tmp_path, """
        runs = 300
        [vary]
        gust_std_m_s = { normal = [0.5, 1.0], min = 0.0, max = 1.0 }
        params.MPC_XY_P = { loguniform = [0.5, 2.0] }
        seed = { randint = [10, 20] }
        controller = { choice = ["pid", "euler-pid"], weights = [3, 1] }
        wind_ned_m_s = { uniform = [[-1.0, -2.0, 0.0], [1.0, 2.0, 0.0]] }
    """)
    runs = c.expand()
    gust = [r.varied["gust_std_m_s"] for r in runs]
    assert min(gust) == 0.0 and max(gust) == 1.0  # clipped, and the normal reaches both clips in 300 draws
    assert all(0.5 <= r.varied["params.MPC_XY_P"] <= 2.0 for r in runs)
    assert {r.varied["seed"] for r in runs} <= set(range(10, 20))
    ctl = [r.varied["controller"] for r in runs]
    assert 150 < ctl.count("pid") < 270  # weights 3:1
    for r in runs:
        n, e, d = r.spec["scenario"]["wind_ned_m_s"]
        assert -1.0 <= n <= 1.0 and -2.0 <= e <= 2.0 and d == 0.0


def test_ranges_and_linspace(tmp_path):
    c = campaign(tmp_path, """
        [vary]
        seed = { range = [0, 6, 2] }
        gust_std_m_s = { range = [0.0, 1.0, 0.25] }
        params.MPC_XY_P = { linspace = [0.5, 1.0, 3] }
    """)
    assert c.axes[0].values == [0, 2, 4]
    assert c.axes[1].values == [0.0, 0.25, 0.5, 0.75]
    assert c.axes[2].values == [0.5, 0.75, 1.0]
    assert c.n_runs == 36


def test_components_events_and_params_paths(tmp_path):
    c = campaign(tmp_path, """
        [overrides]
        duration_s = 6.0
        wind_ned_m_s.1 = 1.5
        events.1.alt_m = 4.0
        params.MPC_XY_VEL_MAX = 3.0
    """)
    (r,) = c.expand()
    sc = r.spec["scenario"]
    assert sc["duration_s"] == 6.0
    assert sc["wind_ned_m_s"] == [0.0, 1.5, 0.0]
    assert sc["events"][1]["alt_m"] == 4.0 and sc["events"][1]["action"] == "takeoff"
    assert sc["params"]["MPC_XY_VEL_MAX"] == 3.0


def test_airframe_overrides_change_the_plant_and_pin_the_firmware_to_the_nominal_airframe(tmp_path):
    c = campaign(tmp_path, """
        [overrides]
        airframe.body.mass_kg = 0.55
        noise_scale = 2.0
    """)
    (r,) = c.expand()
    doc = r.spec["airframe"]["toml"]
    assert r.spec["airframe"]["name"] == "luukkonen"
    assert doc["body"]["mass_kg"]["value"] == 0.55
    assert "campaign override" in doc["body"]["mass_kg"]["source"]
    assert doc["sensors"]["gyro"]["noise_std"]["value"] == pytest.approx(0.01)
    assert doc["sensors"]["gps"]["noise_std_h_m"]["value"] == pytest.approx(0.1)
    assert doc["sensors"]["gyro"]["bias_std"]["value"] == pytest.approx(0.002)  # not noise: unchanged
    fw = r.spec["firmware_params"]
    # what the firmware was configured for: the hover thrust of the nominal mass (0.468 kg)
    assert fw["MPC_THR_HOVER"] == pytest.approx(fcu_defaults("luukkonen")["MPC_THR_HOVER"])
    assert "MPC_THR_HOVER" in fw
    same = campaign(tmp_path, """
        firmware_airframe = "same"
        [overrides]
        airframe.body.mass_kg = 0.55
    """).expand()[0]
    assert same.spec["firmware_params"] == {}


def test_the_airframe_document_writes_back_to_an_airframe_the_sim_loads(tmp_path):
    from fcuemu.sim.airframe import load_airframe
    from fcuemu.tools.campaign.runproc import materialize

    c = campaign(tmp_path, """
        [overrides]
        airframe.body.mass_kg = 0.5
        airframe.rotors.0.y_m = 0.25
    """)
    raw = materialize(c.expand()[0].spec, str(tmp_path))
    af = load_airframe(raw["airframe"])
    assert af.mass_kg == pytest.approx(0.5)
    assert af.rotors[0].y_m == pytest.approx(0.25)
    assert raw["params"]["MPC_THR_HOVER"] == pytest.approx(fcu_defaults("luukkonen")["MPC_THR_HOVER"])
    assert raw["params"]["CA_ROTOR0_PY"] == pytest.approx(0.225)


def test_an_airframe_the_sim_would_refuse_is_refused_when_the_campaign_loads(tmp_path):
    with pytest.raises(CampaignError, match="PX4 quad"):
        campaign(tmp_path, """
            [overrides]
            airframe.rotors.0.x_m = 0.01
        """)


def test_run_ids_follow_the_content(tmp_path):
    base = """
        runs = 4
        [vary]
        seed = { sequence = 0 }
    """
    a = campaign(tmp_path, base).expand()
    b = campaign(tmp_path, base + """
        [[metric]]
        signal = "x"
        kind = "rmse"
        ref = 0.0
    """).expand()
    c = campaign(tmp_path, base).with_mode("mil").expand()
    assert [r.run_id for r in a] == [r.run_id for r in campaign(tmp_path, base).expand()]
    assert not {r.run_id for r in a} & {r.run_id for r in b}
    assert not {r.run_id for r in a} & {r.run_id for r in c}
    # a shorter campaign over the same axes is a prefix of the longer one: same ids
    longer = campaign(tmp_path, base.replace("runs = 4", "runs = 8")).expand()
    assert [r.run_id for r in longer[:4]] == [r.run_id for r in a]


@pytest.mark.parametrize("body, message", [
    ("[vary]\nseed = { uniform = [0, 1] }\n", "need `runs`"),
    ("runs = 5\n[vary]\nseed = [1, 2]\n", "not a positive multiple"),
    ("runs = 4\n[vary]\nseed = [1, 2]\n", "nothing random varies"),
    ("runs = 2\n[vary]\nbogus = { uniform = [0, 1] }\n", "not a path campaigns vary"),
    ("[vary]\nairframe.body.nope = [1.0]\n", "the airframe has no"),
    ("[vary]\nevents.9.alt_m = [1.0]\n", "events.N.FIELD"),
    ("runs = 2\n[vary]\nseed = { uniform = [1, 0] }\n", "lo <= hi"),
    ("[vary]\nseed = { values = [1], zip = 'a' }\nnoise = { values = [true, false], zip = 'a' }\n", "zip group"),
    ("[vary]\nduration_s = [-1.0]\n", "does not build"),
    ("[[metric]]\nsignal = 'x'\nkind = 'median'\n", "kind 'median'"),
    ("worst_by = 'nope'\n", "not a metric"),
    ("wat = 1\n", "unknown keys"),
])
def test_bad_files_say_what_is_wrong(tmp_path, body, message):
    with pytest.raises(CampaignError, match=message):
        campaign(tmp_path, body)


def test_a_missing_scenario_names_the_built_ins(tmp_path):
    with pytest.raises(CampaignError, match="built-in"):
        spec.load(write(tmp_path, 'scenario = "no-such-scenario"\n'))


def test_a_built_in_scenario_by_name(tmp_path):
    c = spec.load(write(tmp_path, 'scenario = "hover"\nruns = 2\n[vary]\nseed = { sequence = 7 }\n'))
    assert c.scenario_path.endswith("hover.toml")
    assert [r.spec["scenario"]["seed"] for r in c.expand()] == [7, 8]
