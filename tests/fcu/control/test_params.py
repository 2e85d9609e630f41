import subprocess
import sys

import pytest

from fcuemu.fcu.control.chain import ControlChain
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.params.registry import all_definitions
from fcuemu.sim.airframe import list_airframes, load_airframe
from fcuemu.tools.airframes import GAIN_OVERRIDES, SEED000_PRESETS, airframe_params_from

OURS = ("MC_", "MPC_", "CA_", "VEH_", "EUL_", "BS_", "ATT_CTRL_MODE", "THR_MDL_FAC", "IMU_DGYRO_CUTOFF")


def test_names_fit_mavlink_and_every_one_is_documented():
    mine = [d for n, d in all_definitions().items() if n.startswith(OURS)]
    assert len(mine) > 60
    for d in mine:
        assert len(d.name) <= 16 and d.description and d.min <= d.default <= d.max


def test_defaults_are_the_luukkonen_airframe():
    p = ParamRegistry()
    af = load_airframe("luukkonen")
    want = airframe_params_from(af)
    for k, v in want.items():
        # MPC_THR_HOVER keeps PX4's default 0.5 (luukkonen: 0.497)
        assert p[k] == pytest.approx(v, rel=1e-2 if k == "MPC_THR_HOVER" else 1e-6), k


@pytest.mark.parametrize("name", list_airframes())
def test_every_stock_airframe_gives_valid_params_and_a_chain(name):
    af = load_airframe(name)
    p = ParamRegistry()
    vals = airframe_params_from(af)
    p.set_defaults(vals)
    assert set(GAIN_OVERRIDES.get(name, {})) <= set(vals)
    assert p["MPC_THR_HOVER"] == pytest.approx(1 / af.thrust_to_weight(), rel=1e-3)
    ch = ControlChain(p)
    assert ch.mixer.alloc.n == 4


@pytest.mark.parametrize("preset", sorted(SEED000_PRESETS))
def test_seed_presets_are_valid_params(preset):
    p = ParamRegistry()
    for k, v in SEED000_PRESETS[preset].items():
        p.set(k, v)


def test_chain_rebuilds_on_param_change_and_keeps_state():
    p = ParamRegistry()
    ch = ControlChain(p)
    ch.rate_ctrl.pids[0].integral = 0.1
    p.set("MC_ROLLRATE_P", 0.2)
    assert ch.refresh()
    assert ch.rate_ctrl.gains.p[0] == pytest.approx(0.2) and ch.rate_ctrl.pids[0].integral == 0.1
    assert not ch.refresh()
    p.set("ATT_CTRL_MODE", 2)
    ch.refresh()
    assert ch.mode == 2 and ch.rate_ctrl.pids[0].integral == 0.0      # mode change resets


def test_control_package_imports_neither_sim_nor_numpy():
    code = ("import sys, fcuemu.fcu.control; "
            "bad = [m for m in sys.modules if m.split('.')[0] == 'numpy' "
            "or m.split('.')[:2] in (['fcuemu', 'sim'], ['fcuemu', 'groundstation'], ['fcuemu', 'tools'])]; "
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
