"""`fcuemu view` and `fcuemu sitl --view` on bad input or without the viewer package: one line, exit 2."""

import os
import subprocess
import sys

import pytest

from fcuemu.tools.cli import main

from .flights import write_log_dir

# The interpreter with rerun-sdk made unimportable, as on a machine without the `view` extra.
WITHOUT_RERUN = ("import sys; sys.modules['rerun'] = None; sys.modules['rerun.blueprint'] = None; "
                 "from fcuemu.tools.cli import main; sys.exit(main(sys.argv[1:]))")


def _run(args, without_rerun=False, timeout=120):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    cmd = [sys.executable, "-c", WITHOUT_RERUN] if without_rerun else [sys.executable, "-m", "fcuemu.tools.cli"]
    return subprocess.run(cmd + args, capture_output=True, text=True, timeout=timeout, env=env,
                          stdin=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def log_dir(tmp_path_factory):
    return write_log_dir(str(tmp_path_factory.mktemp("cli") / "log"), duration_s=6.0)


class _InProcess:
    def __init__(self, argv, capsys):
        self.returncode = main(argv)
        captured = capsys.readouterr()
        self.stdout, self.stderr = captured.out, captured.err


def _one_line(p, *words):
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2, p.stderr
    assert len(lines) == 1 and lines[0].startswith(("fcuemu view: ", "fcuemu sitl: ")), p.stderr
    for w in words:
        assert w in lines[0]
    assert "Traceback" not in p.stderr


@pytest.mark.parametrize("kind", ["empty", "missing", "garbage"])
def test_a_bad_log_folder_is_one_line_and_exit_2(tmp_path, kind, capsys):
    folder = tmp_path / "logs"
    folder.mkdir()
    if kind == "garbage":
        (folder / "sim_states.bin").write_bytes(b"\x00\x01 not a header\n")
    target = str(folder / "nope") if kind == "missing" else str(folder)
    argv = ["view", target, "--snapshot", str(tmp_path / "x.png")]
    _one_line(_run(argv) if kind == "empty" else _InProcess(argv, capsys), target)  # once as a real command
    assert not (tmp_path / "x.png").exists()


def test_a_missing_viewer_package_is_one_line_and_exit_2_and_the_snapshot_needs_none(log_dir, tmp_path):
    _one_line(_run(["view", log_dir], without_rerun=True), "rerun-sdk", "pip install 'fcuemu[view]'")
    png = tmp_path / "end.png"
    p = _run(["view", log_dir, "--snapshot", str(png), "--at", "3"], without_rerun=True)
    assert p.returncode == 0, p.stderr
    assert png.stat().st_size > 10_000 and "t = 3.00 s" in p.stdout


def test_sitl_view_checks_the_viewer_before_it_starts_a_vehicle():
    p = _run(["sitl", "--view", "--speed", "0", "--instance", "auto"], without_rerun=True, timeout=30)
    _one_line(p, "--view", "fcuemu[view]")
    assert "ready" not in p.stdout


@pytest.mark.parametrize("args, words", [
    ([], ["give a log"]),
    (["--at", "2"], ["--at needs --snapshot"]),
    (["--snapshot", "out.jpg"], [".png"]),
    (["--snapshot", "/nonexistent-dir/x.png"], ["no directory"]),
    (["--snapshot", "{tmp}/x.png", "--at", "99"], ["--at 99", "outside the flight"]),
    (["--airframe", "no-such-frame", "--save", "{tmp}/x.rrd"], ["--airframe no-such-frame"]),
])
def test_bad_options_are_one_line_and_exit_2(log_dir, tmp_path, args, words, capsys):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    _one_line(_InProcess(["view"] + ([log_dir] if args else []) + args, capsys), *words)
