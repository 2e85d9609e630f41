"""`fcuemu replay` as a user runs it: a subprocess, CSV in, CSV out, clear errors."""

import csv
import math
import subprocess
import sys
from pathlib import Path

import pytest

from fcuemu.sim.airframe import load_airframe
from fcuemu.sim.dynamics import rest_state
from fcuemu.sim.plant import Plant, PlantConfig
from fcuemu.tools.replay import OUTPUT_COLUMNS

REPO = Path(__file__).resolve().parents[2]
G = 9.80665


def fcuemu(*args):
    return subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "replay", *map(str, args)], cwd=REPO,
                          capture_output=True, text=True, timeout=60)


def write_csv(path, header, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    return path


def read_out(path):
    with open(path, newline="") as fh:
        r = csv.reader(fh)
        header = next(r)
        return header, [[float(v) for v in row] for row in r]


def test_hover_and_manoeuvre_happy_path(tmp_path):
    af = load_airframe("seed003")
    wh = af.hover_omega_rad_s()
    rows = [(k * 0.1, wh, wh, wh, wh) for k in range(10)]
    rows += [(1.0 + k * 0.05, wh * 1.05, wh * 0.95, wh * 1.0, wh * 1.0) for k in range(10)]
    rows += [(1.5 + k * 0.0037, wh * 1.1, wh * 1.1, wh * 1.1, wh * 1.1) for k in range(1, 30)]  # off the 4 ms grid
    src = write_csv(tmp_path / "in.csv", ["t", "w1", "w2", "w3", "w4"], rows)
    out = tmp_path / "out.csv"
    r = fcuemu("--airframe", "seed003", "--inputs", src, "--out", out)
    assert r.returncode == 0, r.stderr
    header, data = read_out(out)
    assert tuple(header) == OUTPUT_COLUMNS
    assert len(data) == len(rows)
    assert [d[0] for d in data] == [row[0] for row in rows]
    # hover part: stays put at the origin
    for d in data[:10]:
        assert max(abs(v) for v in d[1:7]) < 1e-9 and d[7] == pytest.approx(1.0)
        assert d[17:21] == pytest.approx([wh] * 4)
    # the same numbers as driving the plant directly
    p = Plant(af, PlantConfig(noise=False, ground=False))
    p.set_state(rest_state((0, 0, 0), 0.0, (wh,) * 4))
    t_us = 0
    for (t, *w), d in zip(rows, data):
        p.advance(int(round(t * 1e6)) - t_us)
        t_us = int(round(t * 1e6))
        assert p.x[0:13] == pytest.approx(d[1:14], abs=1e-12) and p.x[13:17] == pytest.approx(d[17:21], abs=1e-9)
        p.set_rotor_speed_command(w)
    # motor 1 (front-right) faster, 2 (rear-left) slower for 0.5 s: rolls left, pitches up
    roll, pitch = data[19][14], data[19][15]
    assert roll < -0.05 and pitch > 0.05
    assert data[10][3] == pytest.approx(0.0, abs=1e-9) and data[-1][3] != data[19][3]


def test_ground_flag(tmp_path):
    rows = [(k * 0.25, 0, 0, 0, 0) for k in range(5)]
    src = write_csv(tmp_path / "in.csv", ["t", "w1", "w2", "w3", "w4"], rows)
    on, off = tmp_path / "on.csv", tmp_path / "off.csv"
    assert fcuemu("--airframe", "luukkonen", "--inputs", src, "--out", on, "--ground").returncode == 0
    r = fcuemu("--airframe", "luukkonen", "--inputs", src, "--out", off, "--physics-dt-us", "1000")
    assert r.returncode == 0, r.stderr
    assert all(d[3] == 0.0 for d in read_out(on)[1])
    falls = read_out(off)[1]
    m, a = 0.468, 0.25  # luukkonen: linear drag
    t = 1.0
    vt = m * G / a
    assert falls[-1][3] == pytest.approx(vt * (t - m / a * (1 - math.exp(-a * t / m))), abs=1e-9)


def test_extra_columns_comments_and_user_airframe(tmp_path):
    af_file = tmp_path / "mine.toml"
    af_file.write_text((REPO / "sim" / "airframes" / "seed000.toml").read_text())
    src = tmp_path / "in.csv"
    src.write_text("# logged 2024-01-01\nw4, t ,w3,w2,w1,note\n700,0,700,700,700,a\n700,0.5,700,700,700,b\n")
    out = tmp_path / "out.csv"
    r = fcuemu("--airframe", af_file, "--inputs", src, "--out", out)
    assert r.returncode == 0, r.stderr
    assert len(read_out(out)[1]) == 2


def test_clamps_above_omega_max_with_a_warning(tmp_path):
    src = write_csv(tmp_path / "in.csv", ["t", "w1", "w2", "w3", "w4"], [(0, 5000, 0, 0, 0), (0.1, 0, 0, 0, 0)])
    r = fcuemu("--airframe", "luukkonen", "--inputs", src, "--out", tmp_path / "o.csv")
    assert r.returncode == 0 and "warning" in r.stderr and "clamped" in r.stderr
    assert read_out(tmp_path / "o.csv")[1][0][17] == load_airframe("luukkonen").omega_max_rad_s


BAD = {
    "missing_column": ("t,w1,w2,w3\n0,1,1,1\n", "missing column(s) w4"),
    "time_backwards": ("t,w1,w2,w3,w4\n0,1,1,1,1\n0.2,1,1,1,1\n0.1,1,1,1,1\n", "line 4: time goes backwards"),
    "negative_speed": ("t,w1,w2,w3,w4\n0,1,1,1,1\n0.1,1,-3,1,1\n", "line 3: column w2: negative rotor speed"),
    "non_numeric": ("t,w1,w2,w3,w4\n0,1,1,abc,1\n", "line 2: column w3: not a number: 'abc'"),
    "nan": ("t,w1,w2,w3,w4\n0,1,1,nan,1\n", "not a finite number"),
    "short_row": ("t,w1,w2,w3,w4\n0,1,1\n", "line 2: missing value for column w3"),
    "empty": ("", "empty file"),
    "header_only": ("t,w1,w2,w3,w4\n", "no data rows"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_inputs(tmp_path, case):
    text, expect = BAD[case]
    src = tmp_path / "in.csv"
    src.write_text(text)
    r = fcuemu("--airframe", "luukkonen", "--inputs", src, "--out", tmp_path / "o.csv")
    assert_clean_failure(r, expect)
    assert not (tmp_path / "o.csv").exists()


def assert_clean_failure(r, expect):
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert lines[0].startswith("fcuemu replay: error: ") and expect in lines[0], lines[0]


def test_unknown_airframe(tmp_path):
    src = write_csv(tmp_path / "in.csv", ["t", "w1", "w2", "w3", "w4"], [(0, 1, 1, 1, 1)])
    assert_clean_failure(fcuemu("--airframe", "nosuch", "--inputs", src, "--out", tmp_path / "o.csv"),
                         "unknown airframe 'nosuch'")
    bad = tmp_path / "bad.toml"
    bad.write_text((REPO / "sim" / "airframes" / "seed001.toml").read_text().replace(
        'mass_kg = { value = 0.5,', 'mass_kg = { value = -0.5,'))
    assert_clean_failure(fcuemu("--airframe", bad, "--inputs", src, "--out", tmp_path / "o.csv"),
                         "body.mass_kg: must be positive")


def test_unreadable_files(tmp_path):
    assert_clean_failure(fcuemu("--airframe", "luukkonen", "--inputs", tmp_path / "absent.csv", "--out",
                                tmp_path / "o.csv"), "cannot read inputs file")
    assert_clean_failure(fcuemu("--airframe", "luukkonen", "--inputs", tmp_path, "--out", tmp_path / "o.csv"),
                         "cannot read inputs file")
    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"\xff\xfe\x00\x81garbage")
    assert_clean_failure(fcuemu("--airframe", "luukkonen", "--inputs", binary, "--out", tmp_path / "o.csv"),
                         "cannot read inputs file")
    src = write_csv(tmp_path / "in.csv", ["t", "w1", "w2", "w3", "w4"], [(0, 1, 1, 1, 1)])
    assert_clean_failure(fcuemu("--airframe", "luukkonen", "--inputs", src, "--out", tmp_path / "no" / "o.csv"),
                         "cannot write")
    assert_clean_failure(fcuemu("--airframe", "luukkonen", "--inputs", src, "--out", tmp_path / "o.csv",
                                "--physics-dt-us", "0"), "--physics-dt-us must be a positive number")
