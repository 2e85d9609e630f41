"""`gcs` refuses bad input before it opens a link: one line on stderr naming what is wrong, its
documented exit code (64 usage, 5 file), never a traceback, never "no vehicle".

The cases run `gcs`'s real command line in this process with opening a session made a failure: a
file is read and a value judged before any connection. Two run as real subprocesses.
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys

import pytest

from fcuemu.groundstation import cli
from fcuemu.groundstation.commands import dispatch

USAGE, FILE = cli.EXIT_USAGE, cli.EXIT_FILE


def _files(d) -> dict:
    files = {
        "bad.plan": "garbage\n",
        "bad_json.plan": '{"fileType": "Plan", "mission": {"items": [',
        "bad_item.plan": json.dumps({"fileType": "Plan", "version": 1, "mission": {"items": [
            {"type": "SimpleItem", "command": 16, "frame": 3, "params": ["x", 0, 0, 0, 47.0, 8.0, 10.0],
             "autoContinue": True}]}}),
        "bad.waypoints": "QGC WPL 110\n0\t1\t0\t16\t0\t0\n",
        "binary.plan": b"\xff\xfe\x00\x81\x00garbage",
        "bad.params": "1 1 MPC_XY_P notanumber 9\n",
        "bad.json": '{"MPC_XY_P": 1.0',
        "binary.params": b"\xff\xfe\x00\x81\x00",
        "garbage.tlog": random.Random(5).randbytes(3000),
        "keyfile": "",
    }
    out = {}
    for name, text in files.items():
        p = d / name
        p.write_bytes(text if isinstance(text, bytes) else text.encode())
        out[name] = str(p)
    out["dir"] = str(d)
    return out


CASES = [
    # options out of their range, unknown commands and options
    (["--connect-timeout", "-3", "status"], USAGE, "--connect-timeout: must be > 0"),
    (["--connect-timeout", "0", "status"], USAGE, "--connect-timeout"),
    (["--sysid", "0", "status"], USAGE, "--sysid: must be in [1, 255]"),
    (["--sysid", "x", "status"], USAGE, "--sysid"),
    (["--retries", "-1", "arm"], USAGE, "--retries"),
    (["--baud", "0", "status"], USAGE, "--baud"),
    (["status", "--timeout", "-1"], USAGE, "--timeout"),
    (["statuss"], USAGE, "did you mean 'status'"),
    (["status", "--timeot", "3"], USAGE, "did you mean '--timeout'"),
    (["mission", "uplaod", "x.plan"], USAGE, "did you mean 'upload'"),
    (["takeoff", "high"], USAGE, "alt"),
    (["takeoff", "--wait-timeout", "-1"], USAGE, "--wait-timeout"),
    (["watch", "--interval", "0"], USAGE, "--interval"),
    (["watch", "--count", "-1"], USAGE, "--count"),
    (["goto", "1", "2"], USAGE, "goto needs LAT LON ALT"),
    (["goto", "100", "8", "10"], USAGE, "is not a latitude, longitude"),
    (["goto", "47", "8", "10", "--radius", "-1"], USAGE, "--radius"),
    (["goto", "47", "8", "10", "--speed", "0"], USAGE, "--speed"),
    (["goto", "47", "8", "10", "--yaw", "720"], USAGE, "--yaw"),
    (["mode", "POSCTLL"], USAGE, "unknown flight mode 'POSCTLL' (did you mean 'POSCTL'?)"),
    (["wait", "altt>3"], USAGE, "unknown condition variable 'altt' (did you mean 'alt'?)"),
    (["wait", "alt>high"], USAGE, "is not a number"),
    (["wait", "armed", "--timeout", "0"], USAGE, "--timeout"),
    (["param", "set", "MPC_XY_P", "fast"], USAGE, "'fast' is not a number"),
    (["param", "set", "MPC_XY_P", "nan"], USAGE, "not a finite number"),
    (["mission", "start", "--first", "-1"], USAGE, "--first"),
    (["mission", "download", "x.foo"], USAGE, "cannot tell the format from the name"),
    (["link", "--duration", "0"], USAGE, "--duration"),
    (["vehicles", "--listen", "-1"], USAGE, "--listen"),
    (["signing", "setup", "--tries", "0"], USAGE, "--tries"),
    (["plot", "x.tlog", "ATTITUDE.roll", "--from-sysid", "0"], USAGE, "--from-sysid"),
    # files: read and checked before connecting
    (["mission", "upload", "{dir}/absent.plan"], FILE, "cannot read"),
    (["mission", "upload", "{bad.plan}"], FILE, "neither a QGroundControl .plan"),
    (["mission", "upload", "{bad_json.plan}"], FILE, "bad_json.plan"),
    (["mission", "upload", "{bad_item.plan}"], FILE, "bad_item.plan"),
    (["mission", "upload", "{bad.waypoints}"], FILE, "bad.waypoints"),
    (["mission", "upload", "{binary.plan}"], FILE, "not a text file"),
    (["mission", "upload", "{dir}"], FILE, "cannot read"),
    (["mission", "download", "{dir}/absent/dir/x.plan"], FILE, "absent/dir"),
    (["mission", "download", "{dir}"], USAGE, "cannot tell the format"),
    (["param", "load", "{bad.params}"], FILE, "bad.params"),
    (["param", "load", "{bad.json}"], FILE, "not valid JSON"),
    (["param", "load", "{binary.params}"], FILE, "not a text file"),
    (["param", "diff", "{dir}/absent.params"], FILE, "cannot read"),
    (["param", "save", "{dir}/absent/dir/p.params"], FILE, "absent/dir"),
    (["--tlog", "{dir}/absent/dir/s.tlog", "status"], FILE, "cannot write the session log"),
    (["--signing-key", "@{dir}/absent.key", "arm"], FILE, "absent.key"),
    (["log", "info", "{garbage.tlog}"], FILE, "garbage.tlog: not a tlog"),
    (["log", "info", "{dir}"], FILE, "not a file"),
    (["log", "info", "{dir}/absent.tlog"], FILE, "no such log"),
    (["plot", "{garbage.tlog}", "ATTITUDE.roll", "-o", "{dir}/p.png"], FILE, "garbage.tlog: not a tlog"),
    (["plot", "{garbage.tlog}", "ATTITUDE"], FILE, "expected MESSAGE.field"),
    (["plot", "{garbage.tlog}", "ATTITUDE.roll", "-o", "{dir}/absent/dir/p.png"], FILE, "cannot write the plot"),
    (["fence", "upload", "{dir}/absent.plan"], FILE, "absent.plan"),
    (["fence", "upload", "{bad.plan}"], FILE, "bad.plan"),
    (["rally", "upload", "{bad_json.plan}"], FILE, "bad_json.plan"),
    (["fence", "download", "{dir}/absent/dir/f.plan"], FILE, "absent/dir"),
    (["snapshot", "load", "{garbage.tlog}"], FILE, "garbage.tlog"),
    (["snapshot", "load", "{dir}/absent.snap"], FILE, "absent.snap"),
    (["snapshot", "load"], USAGE, "give FILE or --slot N"),
    (["snapshot", "save", "{dir}/absent/dir/s.snap"], FILE, "absent/dir"),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return _files(tmp_path_factory.mktemp("gcsbad"))


def _resolve(argv, files):
    out = []
    for a in argv:
        for name, path in files.items():
            a = a.replace("{" + name + "}", path)
        out.append(a)
    return out


@pytest.mark.parametrize("argv,code,needle", CASES, ids=[" ".join(c[0]) for c in CASES])
def test_gcs_refuses_bad_input_before_connecting(argv, code, needle, files, capsys, monkeypatch, tmp_path):
    def no_link(a, out):
        raise AssertionError("a session was opened: the input was not checked first")

    monkeypatch.setattr(dispatch, "open_session", no_link)
    monkeypatch.setenv("GCS_LOG_DIR", str(tmp_path))
    monkeypatch.delenv("GCS_SIGNING_KEY", raising=False)
    monkeypatch.setenv("GCS_SIGNING_KEY_FILE", str(tmp_path / "no.key"))
    rc = cli.main(_resolve(argv, files))
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == code, f"exit {rc}: {err}"
    assert len(lines) == 1 and "Traceback" not in err, err
    assert needle in lines[0], lines[0]
    assert "no vehicle" not in err


@pytest.mark.parametrize("args,code,needle", [
    (["--connect-timeout", "-3", "status"], USAGE, "--connect-timeout"),
    (["--connect-timeout", "30", "mission", "upload", "{bad.plan}"], FILE, "neither a QGroundControl .plan"),
])
def test_gcs_processes_refuse_bad_input_at_once(args, code, needle, files, tmp_path):
    env = dict(os.environ, GCS_LOG_DIR=str(tmp_path), GCS_SIGNING_KEY_FILE=str(tmp_path / "no.key"))
    p = subprocess.run([sys.executable, "-m", "fcuemu.groundstation", *_resolve(args, files)], capture_output=True,
                       text=True, timeout=30, env=env)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == code, p.stderr
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in p.stderr, p.stderr
