"""sim.airframe: stock files load, every number has a source, bad files name the field."""

import math
import re
import tomllib
from pathlib import Path

import pytest

from fcuemu.sim.airframe import AIRFRAME_DIR, PX4_LAYOUT, AirframeError, list_airframes, load_airframe

STOCK = ["luukkonen", "seed000", "seed001", "seed003"]
SOURCE_RE = re.compile(r"^(seed 00[0-3]\b|assumed: \S|PX4 \S)")


def test_stock_list():
    assert list_airframes() == sorted(STOCK)


def _leaves(node, path=""):
    """(path, value) of every number / bool / list of numbers not wrapped in {value, source}."""
    if isinstance(node, dict):
        if "value" in node:
            yield path, node
            return
        for k, v in node.items():
            yield from _leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(node, list) and node and all(isinstance(v, dict) for v in node):
        for i, v in enumerate(node, start=1):
            yield from _leaves(v, f"{path}[{i}]")
    else:
        yield path, node


@pytest.mark.parametrize("name", STOCK)
def test_every_number_has_a_source(name):
    raw = tomllib.loads((Path(AIRFRAME_DIR) / f"{name}.toml").read_text())
    n = 0
    for path, leaf in _leaves(raw):
        if path in ("name", "description"):
            assert isinstance(leaf, str)
            continue
        assert isinstance(leaf, dict), f"{name}: {path} = {leaf!r} has no {{ value, source }}"
        assert set(leaf) == {"value", "source"}, f"{name}: {path}: keys {set(leaf)}"
        src = leaf["source"]
        assert isinstance(src, str) and SOURCE_RE.match(src), f"{name}: {path}: source {src!r}"
        n += 1
    assert n > 50


@pytest.mark.parametrize("name", STOCK)
def test_stock_airframe_is_sane(name):
    af = load_airframe(name)
    assert af.name == name
    assert len(af.rotors) == 4
    for (sx, sy, spin), r in zip(PX4_LAYOUT[af.frame], af.rotors):
        assert r.spin == spin
        assert (sx == 0 and r.x_m == 0) or r.x_m * sx > 0
        assert (sy == 0 and r.y_m == 0) or r.y_m * sy > 0
    assert 1.95 < af.thrust_to_weight() < 2.1  # assumed T/W ~ 2
    assert af.omega_min_rad_s < af.hover_omega_rad_s() < af.omega_max_rad_s
    assert 0.005 <= af.motor_tau_s <= 0.1
    assert all(af.sources[k] for k in ("body.mass_kg", "motors.omega_max_rad_s", "rotors[1].x_m"))


def test_seed_specific_numbers():
    s1 = load_airframe("seed001")
    assert s1.frame == "+" and s1.mass_kg == 0.5
    assert s1.drag_linear_kg_s == (0.125, 0.125, 0.125)  # kd 0.25 (an acceleration) x m 0.5
    s3 = load_airframe("seed003")
    rpm2 = (60.0 / (2.0 * math.pi)) ** 2
    assert s3.rotors[0].kt_n_per_rad2_s2 == pytest.approx(8.586e-08 * rpm2, rel=1e-6)
    assert s3.rotors[0].kq_nm_per_rad2_s2 == pytest.approx(4.81e-09 * rpm2, rel=1e-6)
    # seed 003 numbering under FRD: rotor 1 (-d,+d) -> PX4 4, 2 -> 2, 3 -> 3, 4 (+d,+d) -> 1
    assert [r.seed_number for r in s3.rotors] == [4, 2, 3, 1]
    lk = load_airframe("luukkonen")
    assert (lk.mass_kg, lk.inertia_kg_m2, lk.rotor_inertia_kg_m2) == (0.468, (4.856e-3, 4.856e-3, 8.801e-3), 3.357e-5)
    assert lk.rotors[0].kt_n_per_rad2_s2 == 2.98e-6 and lk.rotors[0].kq_nm_per_rad2_s2 == 1.14e-7
    assert lk.drag_linear_kg_s == (0.25, 0.25, 0.25)
    s0 = load_airframe("seed000")
    assert (s0.mass_kg, s0.rotor_inertia_kg_m2) == (0.55, 6.3e-5)
    assert math.hypot(s0.rotors[0].x_m, s0.rotors[0].y_m) == pytest.approx(0.2, rel=1e-8)


def test_user_file_by_path(tmp_path):
    text = (Path(AIRFRAME_DIR) / "luukkonen.toml").read_text().replace('name = "luukkonen"', 'name = "mine"')
    p = tmp_path / "mine.toml"
    p.write_text(text)
    af = load_airframe(str(p))
    assert af.name == "mine" and af.mass_kg == 0.468


MINIMAL = """
frame = "x"
[body]
mass_kg = 1.0
inertia_kg_m2 = [0.01, 0.01, 0.02]
[motors]
omega_max_rad_s = 1000.0
[rotor_defaults]
kt_n_per_rad2_s2 = 5e-6
kq_nm_per_rad2_s2 = 1e-7
[[rotors]]
x_m = 0.1
y_m = 0.1
spin = 1
[[rotors]]
x_m = -0.1
y_m = -0.1
spin = 1
[[rotors]]
x_m = 0.1
y_m = -0.1
spin = -1
[[rotors]]
x_m = -0.1
y_m = 0.1
spin = -1
"""


def test_minimal_user_file_bare_numbers(tmp_path):
    p = tmp_path / "mini.toml"
    p.write_text(MINIMAL)
    af = load_airframe(p)
    assert af.name == "mini" and af.frame == "x" and af.omega_min_rad_s == 0.0
    assert af.effects.drag and not af.effects.quadratic_drag


@pytest.mark.parametrize("edit, field", [
    (("mass_kg = 1.0", "mass_kg = -1.0"), "body.mass_kg"),
    (("mass_kg = 1.0", "mass_kg = \"heavy\""), "body.mass_kg"),
    (("mass_kg = 1.0\n", ""), "body.mass_kg"),
    (("mass_kg = 1.0", "mas_kg = 1.0"), "body.mas_kg"),
    (("inertia_kg_m2 = [0.01, 0.01, 0.02]", "inertia_kg_m2 = [0.01, 0.02]"), "body.inertia_kg_m2"),
    (('frame = "x"', 'frame = "h"'), "frame"),
    (("omega_max_rad_s = 1000.0", "omega_max_rad_s = 0"), "motors.omega_max_rad_s"),
    (("spin = 1\n[[rotors]]\nx_m = -0.1", "spin = 2\n[[rotors]]\nx_m = -0.1"), "rotors[1].spin"),
    (("x_m = 0.1\ny_m = 0.1\nspin = 1", "x_m = -0.1\ny_m = 0.1\nspin = 1"), "rotors[1]"),
    (("kt_n_per_rad2_s2 = 5e-6\n", ""), "rotors[1].kt_n_per_rad2_s2"),
    (("[motors]", "[battery]\ncells = 0\n[motors]"), "battery.cells"),
    (("[motors]", "[effects]\ndrag = 1\n[motors]"), "effects.drag"),
    (("[motors]", "[sensors.gyro]\nnoise_std = -1\n[motors]"), "sensors.gyro.noise_std"),
    (("mass_kg = 1.0", "mass_kg = { value = 1.0, sauce = \"x\" }"), "body.mass_kg"),
])
def test_bad_file_names_the_field(tmp_path, edit, field):
    old, new = edit
    assert old in MINIMAL
    p = tmp_path / "bad.toml"
    p.write_text(MINIMAL.replace(old, new, 1))
    with pytest.raises(AirframeError) as e:
        load_airframe(p)
    msg = str(e.value)
    assert str(p) in msg and f"{field}:" in msg, msg


def test_rotor_count_and_toml_syntax(tmp_path):
    p = tmp_path / "three.toml"
    p.write_text(MINIMAL.rsplit("[[rotors]]", 1)[0])
    with pytest.raises(AirframeError, match="rotors: must be 4"):
        load_airframe(p)
    p.write_text("frame = ")
    with pytest.raises(AirframeError, match="not valid TOML"):
        load_airframe(p)


def test_unknown_name_and_missing_file(tmp_path):
    with pytest.raises(AirframeError, match="unknown airframe 'nope'.*luukkonen"):
        load_airframe("nope")
    with pytest.raises(AirframeError, match="cannot read airframe file"):
        load_airframe(str(tmp_path / "absent.toml"))


def test_ideal_motor_model_and_override():
    import dataclasses

    from fcuemu.sim.airframe import AirframeError, load_airframe, parse_airframe, with_motor_model
    from fcuemu.sim.dynamics import Model

    af = load_airframe("seed000")
    assert Model(af).motor_lag and not Model(with_motor_model(af, "ideal")).motor_lag
    assert with_motor_model(af, None) is af
    with pytest.raises(AirframeError, match="no \\[motors.dc\\]"):
        with_motor_model(af, "dc")
    with pytest.raises(AirframeError, match="motor model"):
        with_motor_model(af, "turbine")
    import tomllib

    raw = tomllib.loads(open(af.path, "rb").read().decode())
    raw["motors"]["model"] = "ideal"
    assert parse_airframe(raw).motor_model == "ideal"
    raw["motors"]["model"] = "steam"
    with pytest.raises(AirframeError, match='motors.model.*"ideal"'):
        parse_airframe(raw)
    assert dataclasses.replace(af, motor_model="ideal").motor_model == "ideal"
