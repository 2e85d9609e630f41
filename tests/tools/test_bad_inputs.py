"""Every `fcuemu` entry point refuses bad input before it starts anything: one line on stderr that
names the field (and, where one is close, what was meant), exit status 2, never a traceback.

The cases run the real command line (`fcuemu.tools.cli.main`) in this process, with process
spawning disabled: a case that got past validation would fail here instead of starting a vehicle.
A few run as real subprocesses too (the console script's path, the child processes' own entries,
the way a user meets them), each well under a second.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest

from fcuemu.tools import cli
from fcuemu.tools.launcher import ProcessGroup

SCENARIO_OK = 'duration_s = 2.0\n[[events]]\nt = 1.0\naction = "arm"\n'
CAMPAIGN_HEAD = 'scenario = "hover"\n'
AIRFRAME_OK = os.path.join(os.path.dirname(__file__), "..", "..", "sim", "airframes", "luukkonen.toml")


def _files(tmp_path) -> dict:
    """The bad files of the table, by name."""
    af = open(AIRFRAME_OK, encoding="utf-8").read()
    files = {
        # scenarios
        "dur_abc.toml": 'duration_s = "abc"\n',
        "home_5.toml": "home = 5\n",
        "home_lat.toml": "home = [95.0, 8.0, 488.0]\n",
        "typo_key.toml": 'duraton_s = 5.0\n',
        "noise_str.toml": 'noise = "false"\n',
        "params_typo.toml": "duration_s = 2.0\n[params]\nMPC_XY_VEL_MAXX = 5.0\n",
        "params_range.toml": "duration_s = 2.0\n[params]\nMPC_XY_VEL_MAX = 500.0\n",
        "params_str.toml": 'duration_s = 2.0\n[params]\nMPC_XY_VEL_MAX = "fast"\n',
        "obstacle_key.toml": 'duration_s = 2.0\n[[obstacles]]\ntype = "cylinder"\ncenter_ne_m = [1, 2]\nradius = 1\n',
        "avoid_goal.toml": 'duration_s = 2.0\n[[events]]\nt = 1.0\naction = "avoid"\n',
        "world_cone.json": '{"obstacles": [{"type": "cone"}]}',
        "world_sectors.json": '{"range_sensor": {"sectors": 80}}',
        "event_field.toml": 'duration_s = 2.0\n[[events]]\nt = 1.0\naction = "takeoff"\nalt_mm = 5\n',
        "event_action.toml": 'duration_s = 2.0\n[[events]]\nt = 1.0\naction = "tekeoff"\n',
        "event_no_t.toml": 'duration_s = 2.0\n[[events]]\naction = "arm"\n',
        "event_late.toml": 'duration_s = 2.0\n[[events]]\nt = 5.0\naction = "arm"\n',
        "event_mode.toml": 'duration_s = 2.0\n[[events]]\nt = 1.0\naction = "mode"\nmode = "POSCTLL"\n',
        "event_fault.toml": 'duration_s = 2.0\n[[events]]\nt = 1.0\naction = "fault"\nname = "gps_lots"\n',
        "event_mission.toml": ('duration_s = 2.0\n[[events]]\nt = 1.0\naction = "mission"\n'
                               'items = [{ cmd = "wayp0int", ned_m = [1.0, 0.0, -2.0] }]\n'),
        "event_param.toml": 'duration_s = 2.0\n[[events]]\nt = 1.0\naction = "param"\nname = "MPC_XY_PP"\nvalue = 1.0\n',
        "event_offboard.toml": 'duration_s = 2.0\n[[events]]\nt = 1.0\naction = "offboard"\npos_ned_m = [0.0, 0.0]\n',
        "assert_signal.toml": 'duration_s = 2.0\n[[assert]]\nsignal = "altt"\nmax = 1.0\n',
        "assert_key.toml": 'duration_s = 2.0\n[[assert]]\nsignal = "alt"\nmax_abs_eror = 1.0\n',
        "assert_empty.toml": 'duration_s = 2.0\n[[assert]]\nsignal = "alt"\n',
        "tolerance.toml": 'duration_s = 2.0\n[tolerances]\npositon = { abs = 1.0 }\n',
        "controller.toml": 'controller = "pdi"\n',
        "airframe_ref.toml": 'airframe = "luukonen"\n',
        "not_toml.toml": "this is = = not toml\n",
        "binary.toml": b"\xff\xfe\x00garbage",
        # campaigns
        "c_key.toml": CAMPAIGN_HEAD + "runz = 3\n",
        "c_runs.toml": CAMPAIGN_HEAD + "runs = -3\n",
        "c_mode.toml": CAMPAIGN_HEAD + 'mode = "sil"\n',
        "c_scenario.toml": 'scenario = "hovr"\n',
        "c_vary_path.toml": CAMPAIGN_HEAD + "[vary]\nseeed = [1, 2]\n",
        "c_vary_param.toml": CAMPAIGN_HEAD + "[vary]\nparams.MPC_XY_PP = [1.0, 2.0]\n",
        "c_vary_range.toml": CAMPAIGN_HEAD + "[vary]\nparams.MPC_XY_P = [1.0, 200.0]\n",
        "c_metric.toml": CAMPAIGN_HEAD + '[[metric]]\nsignal = "x"\nkind = "rmsee"\n',
        "c_metric_signal.toml": CAMPAIGN_HEAD + '[[metric]]\nsignal = "xx"\nkind = "rmse"\n',
        "c_bad_scenario.toml": 'scenario = "event_field.toml"\n',
        "c_distribution.toml": CAMPAIGN_HEAD + "runs = 2\n[vary]\nseed = { unifrom = [0, 4] }\n",
        # airframes
        "af_key.toml": af.replace("[body]", "[body]\nmas_kg = 1.0", 1),
        "af_mass.toml": af.replace("[body]", "[bodyy]", 1),
        "af_neg.toml": "\n".join(("mass_kg = -1.0" if ln.startswith("mass_kg") else ln) for ln in af.splitlines()),
        # parameter files
        "p_typo.json": json.dumps({"format": "fcuemu-params-1", "params": {"MPC_XY_PP": 1.0}}),
        "p_range.json": json.dumps({"MPC_XY_P": 100.0}),
        "p_type.json": json.dumps({"params": {"MPC_XY_P": "fast"}}),
        "p_key.json": json.dumps({"format": "fcuemu-params-1", "parms": {}}),
        "p_json.json": '{"MPC_XY_P": 1.0',
        "p_list.json": "[1, 2, 3]",
    }
    paths = {}
    for name, text in files.items():
        p = tmp_path / name
        p.write_bytes(text if isinstance(text, bytes) else text.encode())
        paths[name] = str(p)
    return paths


# (argv, what the one line must contain). {NAME} is a file of the table.
CASES = [
    # -- fcuemu sitl: options
    (["sitl", "--speed", "-3"], "--speed: must be >= 0"),
    (["sitl", "--speed", "nan"], "--speed"),
    (["sitl", "--duration", "-5"], "--duration: must be > 0"),
    (["sitl", "--duration", "0"], "--duration: must be > 0"),
    (["sitl", "--instance", "foo"], "--instance: 'auto' or an integer"),
    (["sitl", "--instance", "300"], "--instance"),
    (["sitl", "--airframe", "nope"], "--airframe: unknown airframe 'nope'"),
    (["sitl", "--airframe", "luukonen"], "did you mean 'luukkonen'"),
    (["sitl", "--airframe", "missing.toml"], "no airframe file"),
    (["sitl", "--home", "1,2"], "--home"),
    (["sitl", "--home", "91,8,488"], "--home: LAT must be in [-90, 90]"),
    (["sitl", "--wind", "1,x,0"], "--wind"),
    (["sitl", "--gust-std", "-1"], "--gust-std"),
    (["sitl", "--baud", "0"], "--baud"),
    (["sitl", "--seed", "-1"], "--seed"),
    (["sitl", "--peer-timeout", "0"], "--peer-timeout"),
    (["sitl", "--link", "tcp"], "--link: invalid choice"),
    (["sitl", "--sped", "3"], "did you mean '--speed'"),
    (["sitl", "--gcs-link", "baud=-3"], "--gcs-link"),
    (["sitl", "--api-link", "lossy=0.1"], "--api-link"),
    (["sitl", "--gcs-serial", "0"], "--gcs-serial"),
    (["sitl", "--set", "FOO=1"], "--set FOO: unknown parameter"),
    (["sitl", "--set", "MPC_XY_VEL_MAXX=1"], "did you mean 'MPC_XY_VEL_MAX'"),
    (["sitl", "--set", "MPC_XY_P=100"], "--set MPC_XY_P: 100 out of range"),
    (["sitl", "--set", "MPC_XY_P"], "--set expects NAME=VALUE"),
    (["sitl", "--set", "MPC_XY_P=fast"], "--set"),
    (["sitl", "--mavlink", "bogus"], "--mavlink 'bogus'"),
    (["sitl", "--mavlink", "udpin:0.0.0.0:x"], "--mavlink"),
    (["sitl", "--mavlink", "udpin:127.0.0.1:0;loss=2"], "--mavlink"),
    (["sitl", "--signing-key", " "], "signing key"),
    (["sitl", "--params", "{p_typo.json}"], "MPC_XY_PP: unknown parameter (did you mean 'MPC_XY_P'?)"),
    (["sitl", "--params", "{p_range.json}"], "MPC_XY_P: 100 out of range"),
    (["sitl", "--params", "{p_type.json}"], "MPC_XY_P: must be a number"),
    (["sitl", "--params", "{p_key.json}"], "parms: unknown key"),
    (["sitl", "--params", "{p_json.json}"], "not valid JSON"),
    (["sitl", "--params", "{p_list.json}"], "expected a JSON object"),
    (["sitl", "--log-dir", "{p_list.json}/logs"], "--log-dir"),
    (["sitl", "--airframe", "{af_key.toml}"], "body.mas_kg: unknown field"),
    (["sitl", "--airframe", "{af_mass.toml}"], "bodyy: unknown field"),
    (["sitl", "--airframe", "{af_neg.toml}"], "body.mass_kg: must be positive"),
    # -- fcuemu sitl --world: obstacles and the range sensor
    (["sitl", "--world", "{world_cone.json}"], "obstacles[0].type: unknown type 'cone'"),
    (["sitl", "--world", "{world_sectors.json}"], "range_sensor.sectors: must be an integer in [1, 72]"),
    (["sitl", "--world", "hover"], "--world hover: the scenario has no [[obstacles]] or [range_sensor]"),
    (["sitl", "--scenario", "{obstacle_key.toml}"], "obstacles[0].radius: unknown key"),
    (["sitl", "--scenario", "{avoid_goal.toml}"], "events[0].goal_ned_m: missing"),
    # -- fcuemu sitl --scenario: scenario files
    (["sitl", "--scenario", "hovr"], "no scenario 'hovr' (did you mean 'hover'?)"),
    (["sitl", "--scenario", "{dur_abc.toml}"], "duration_s: must be a number"),
    (["sitl", "--scenario", "{home_5.toml}"], "home: must be a list of 3 numbers (got 5)"),
    (["sitl", "--scenario", "{home_lat.toml}"], "home[0] (latitude)"),
    (["sitl", "--scenario", "{typo_key.toml}"], "duraton_s: unknown key"),
    (["sitl", "--scenario", "{noise_str.toml}"], "noise: must be true or false"),
    (["sitl", "--scenario", "{params_typo.toml}"], "params.MPC_XY_VEL_MAXX: unknown parameter (did you mean"),
    (["sitl", "--scenario", "{params_range.toml}"], "params.MPC_XY_VEL_MAX: 500 out of range"),
    (["sitl", "--scenario", "{params_str.toml}"], "params.MPC_XY_VEL_MAX: must be a number"),
    (["sitl", "--scenario", "{event_field.toml}"], "events[0].alt_mm: unknown key (allowed: action, alt_m, t; "
                                                   "did you mean 'alt_m'?)"),
    (["sitl", "--scenario", "{event_action.toml}"], "events[0].action: unknown action 'tekeoff' (did you mean"),
    (["sitl", "--scenario", "{event_no_t.toml}"], "events[0].t: missing"),
    (["sitl", "--scenario", "{event_late.toml}"], "events[0].t: 5.0 is outside"),
    (["sitl", "--scenario", "{event_mode.toml}"], "events[0].mode: unknown mode 'POSCTLL' (did you mean 'POSCTL'?)"),
    (["sitl", "--scenario", "{event_fault.toml}"], "events[0].name: unknown name 'gps_lots' (did you mean 'gps_lost'?)"),
    (["sitl", "--scenario", "{event_mission.toml}"], "events[0].items[0].cmd: unknown cmd 'wayp0int' (did you mean 'waypoint'?)"),
    (["sitl", "--scenario", "{event_param.toml}"], "MPC_XY_PP: unknown parameter"),
    (["sitl", "--scenario", "{event_offboard.toml}"], "events[0].pos_ned_m: must be a list of 3 numbers"),
    (["sitl", "--scenario", "{assert_signal.toml}"], "assert[0].signal: unknown signal 'altt' (did you mean 'alt'?)"),
    (["sitl", "--scenario", "{assert_key.toml}"], "assert[0].max_abs_eror: unknown key"),
    (["sitl", "--scenario", "{assert_empty.toml}"], "assert[0]: nothing to check"),
    (["sitl", "--scenario", "{tolerance.toml}"], "tolerances.positon: unknown key"),
    (["sitl", "--scenario", "{controller.toml}"], "controller: unknown controller 'pdi'"),
    (["sitl", "--scenario", "{airframe_ref.toml}"], "airframe: 'luukonen' is neither a stock airframe (did you mean"),
    (["sitl", "--scenario", "{not_toml.toml}"], "not valid TOML"),
    (["sitl", "--scenario", "{binary.toml}"], "not valid TOML"),
    # -- fcuemu fcu / sim (their options; their files)
    (["fcu", "--instance", "x"], "--instance"),
    (["fcu", "--sysid", "0"], "--sysid: must be in [1, 255]"),
    (["fcu", "--peer-timeout", "-1"], "--peer-timeout"),
    (["fcu", "--airframe", "nope"], "--airframe: unknown airframe"),
    (["fcu", "--hil-connect-timeout", "0"], "--hil-connect-timeout"),
    (["fcu", "--hil", "udpout:127.0.0.1:99999"], "--hil: 'udpout:127.0.0.1:99999': bad MAVLink URL 'udpout:127.0.0.1:99999': port must be in [1, 65535]"),
    (["fcu", "--hil", "bogus"], "--hil: 'bogus': not udpin:, udpout:, tcpin:, tcp: or serial:DEVICE:BAUD"),
    (["fcu", "--mavlink", "udpin:0.0.0.0:70000"], "--mavlink: 'udpin:0.0.0.0:70000': bad MAVLink URL 'udpin:0.0.0.0:70000': port must be in [0, 65535]"),
    (["fcu", "--mavlink", "udpin:0.0.0.0:0;loss=2"], "--mavlink: 'udpin:0.0.0.0:0;loss=2': link spec 'loss=2'"),
    (["fcu", "--gcs-url", "serial:/dev/ttyUSB0:0"], "--gcs-url: 'serial:/dev/ttyUSB0:0': bad MAVLink URL 'serial:/dev/ttyUSB0:0': the baud rate must be positive"),
    (["sitl", "--mavlink", "udpout:127.0.0.1:99999"], "--mavlink 'udpout:127.0.0.1:99999': bad MAVLink URL"),
    (["sim", "--speed", "-1"], "--speed"),
    (["sim", "--home", "1,2,3,4"], "--home"),
    (["sim", "--instance", "-1"], "--instance"),
    (["sim", "--physics-dt-us", "0"], "--physics-dt-us"),
    (["sim", "--truth-rate", "-1"], "--truth-rate"),
    (["sim", "--hil", "tcp:127.0.0.1:4560"], "--hil: 'tcp:127.0.0.1:4560': use udp:HOST:PORT, serial:DEVICE:BAUD"),
    (["sim", "--hil", "udp:127.0.0.1:70000"], "--hil: 'udp:127.0.0.1:70000': port must be in [0, 65535]"),
    (["sim", "--hil", "pty:0"], "--hil: 'pty:0': baud must be in [1, 100000000]"),
    # -- fcuemu vserial / replay
    (["vserial", "--baud", "-1"], "--baud"),
    (["vserial", "--rate-scale", "-2"], "--rate-scale"),
    (["replay", "--airframe", "nope", "--inputs", "in.csv", "--out", "out.csv"], "unknown airframe 'nope'"),
    (["replay", "--airframe", "luukkonen", "--inputs", "in.csv", "--out", "out.csv", "--physics-dt-us", "-4"],
     "--physics-dt-us must be a positive number"),
    (["replay", "--airframe", "luukkonen"], "required"),
    # -- fcuemu pil
    (["pil", "--scenario", "hovr"], "did you mean 'hover'"),
    (["pil", "--scenario", "{event_field.toml}"], "events[0].alt_mm: unknown key"),
    (["pil", "--scenario", "hover", "--speeds", "-1"], "--speeds"),
    (["pil", "--scenario", "hover", "--speeds", "fast"], "--speeds"),
    (["pil", "--scenario", "hover", "--jobs", "0"], "--jobs"),
    (["pil", "--scenario", "hover", "--pil-set", "MPC_XY_PP=1"], "--pil-set MPC_XY_PP: unknown parameter"),
    (["pil", "--scenario", "hover", "--airframe", "nope"], "--airframe"),
    (["pil"], "one of the arguments --scenario --all is required"),
    # -- fcuemu analyze
    (["analyze", "step", "--axis", "rol"], "--axis: unknown axis 'rol' (did you mean 'roll'?)"),
    (["analyze", "step", "--controller", "pdd"], "did you mean 'pd'"),
    (["analyze", "step", "--wind", "1,2"], "--wind"),
    (["analyze", "step", "--alt", "-5"], "--alt"),
    (["analyze", "step", "--params", "nope.json"], "--params: no parameter file"),
    (["analyze", "step", "--params", "{p_typo.json}"], "did you mean 'MPC_XY_P'"),
    (["analyze", "linear", "--set", "FOO=1"], "--set FOO: unknown parameter"),
    (["analyze", "linear", "--axis", "x"], "--axis: unknown axis 'x'"),
    (["analyze", "open-loop", "--delta", "0"], "--delta"),
    (["analyze", "motor", "--airframe", "nope"], "--airframe"),
    (["analyze", "stepp"], "did you mean 'step'"),
    # -- fcuemu tune
    (["tune", "--axis", "roll", "--budget", "1"], "--budget"),
    (["tune", "--axis", "rol"], "--axis: invalid choice: 'rol'"),
    (["tune", "--axis", "roll", "--controller", "pidd"], "did you mean 'pid'"),
    (["tune", "--axis", "roll", "--start", "nope.json"], "--start: no parameter file"),
    (["tune", "--axis", "roll", "--start", "{p_range.json}"], "MPC_XY_P: 100 out of range"),
    (["tune", "--axis", "roll", "--max-overshoot", "-1"], "--max-overshoot"),
    (["tune", "--axis", "roll", "--min-phase-margin", "200"], "--min-phase-margin"),
    # -- fcuemu campaign: options and campaign files
    (["campaign", "nope.toml"], "cannot read campaign nope.toml"),
    (["campaign", "{c_key.toml}"], "unknown keys ['runz'] (did you mean 'runs'?)"),
    (["campaign", "{c_runs.toml}"], "runs: must be an integer >= 1"),
    (["campaign", "{c_mode.toml}"], "mode: unknown mode 'sil'"),
    (["campaign", "{c_scenario.toml}"], "no scenario 'hovr' (did you mean 'hover'?)"),
    (["campaign", "{c_vary_path.toml}"], "seeed: not a path campaigns vary (did you mean 'seed'?)"),
    (["campaign", "{c_vary_param.toml}"], "params.MPC_XY_PP: unknown parameter"),
    (["campaign", "{c_vary_range.toml}"], "params.MPC_XY_P = 200.0"),
    (["campaign", "{c_metric.toml}"], "metric[0].kind: unknown kind 'rmsee' (did you mean 'rmse'?)"),
    (["campaign", "{c_metric_signal.toml}"], "metric[0].signal: unknown signal"),
    (["campaign", "{c_distribution.toml}"], "seed"),
    (["campaign", "{event_field.toml}"], "unknown keys ['duration_s', 'events']"),
    (["campaign", "{c_bad_scenario.toml}"], "scenario: " ),
    (["campaign", "{c_key.toml}", "--jobs", "0"], "--jobs"),
    (["campaign", "{c_key.toml}", "--timeout", "-1"], "--timeout"),
    (["campaign", "{c_key.toml}", "--retries", "-1"], "--retries"),
    # -- fcuemu bench, soak; the umbrella command
    (["bench", "--runs", "0"], "--runs"),
    (["bench", "--only", "lockstepudp"], "--only: unknown benchmark 'lockstepudp' (did you mean 'lockstep_udp'?)"),
    (["bench", "--seconds", "-1"], "--seconds"),
    (["bench", "--campaign-runs", "1"], "--campaign-runs"),
    (["soak", "--frames", "-1"], "--frames"),
    (["soak", "--cycles", "0"], "--cycles"),
    (["soak", "--only", "fuz"], "did you mean 'fuzz'"),
    (["sitll"], "invalid choice: 'sitll'"),
    ([], "COMMAND"),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return _files(tmp_path_factory.mktemp("bad"))


@pytest.fixture
def no_spawn(monkeypatch):
    """A case that got past validation would start a process: make that a failure instead."""
    def refuse(self, name, argv, stdout_lines=False):
        raise AssertionError(f"validation let {name} start: {argv}")

    monkeypatch.setattr(ProcessGroup, "spawn", refuse)


def _resolve(argv, files) -> list:
    out = []
    for a in argv:
        if a.startswith("{") and "}" in a:
            name, rest = a[1:].split("}", 1)
            a = files[name] + rest
        out.append(a)
    return out


@pytest.mark.parametrize("argv,needle", CASES, ids=[" ".join(c[0]) or "(none)" for c in CASES])
def test_a_bad_input_is_one_line_naming_the_field_and_exit_2(argv, needle, files, no_spawn, capsys, tmp_path,
                                                            monkeypatch):
    monkeypatch.chdir(tmp_path)
    t0 = time.monotonic()
    rc = cli.main(_resolve(argv, files))
    elapsed = time.monotonic() - t0
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, f"exit {rc}; stderr: {err}"
    assert "Traceback" not in err
    if argv:  # bare `fcuemu` prints its help (the list of commands) on stderr
        assert len(lines) == 1, f"not one line: {err!r}"
    assert needle in err, f"{needle!r} not in {err!r}"
    assert elapsed < 5.0, f"validation took {elapsed:.1f} s"


def _run(args, **kw):
    t0 = time.monotonic()
    p = subprocess.run(args, capture_output=True, text=True, timeout=60, **kw)
    return p, time.monotonic() - t0


@pytest.mark.parametrize("args,needle", [
    (["fcuemu", "sitl", "--speed", "-3"], "--speed: must be >= 0"),
    ([sys.executable, "-m", "fcuemu.fcu", "--instance", "x"], "--instance"),
    ([sys.executable, "-m", "fcuemu.sim", "--airframe", "nope"], "unknown airframe 'nope'"),
    ([sys.executable, "-m", "fcuemu.tools.child", "fcu", "--sysid", "300"], "--sysid"),
], ids=["fcuemu", "fcu", "sim", "child"])
def test_real_processes_refuse_bad_input_in_one_line(args, needle, tmp_path):
    if args[0] == "fcuemu":
        args = [sys.executable, "-m", "fcuemu.tools.cli"] + args[1:]
    p, elapsed = _run(args, cwd=tmp_path)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2, p.stderr
    assert len(lines) == 1 and needle in lines[0], p.stderr
    assert "Traceback" not in p.stderr and not p.stdout.strip()
    assert elapsed < 10.0


@pytest.mark.parametrize("option,name,needle", [
    ("--params", "p_typo.json", "did you mean 'MPC_XY_P'"),
    ("--defaults", "p_range.json", "defaults file"),
    ("--defaults", "p_json.json", "not valid JSON"),
])
def test_the_fcu_refuses_a_bad_parameter_or_defaults_file_before_it_opens_a_link(option, name, needle, files,
                                                                                   capsys):
    rc = cli.main(["fcu", "--instance", "250", "--no-api-link", "--no-gcs-link", "--hil", "udpout:127.0.0.1:9",
                   "--hil-connect-timeout", "0.5", option, files[name]])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, err
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err, err


def test_a_closed_stdout_ends_quietly(tmp_path):
    """`fcuemu campaign FILE --list | head`: the reader goes away; no BrokenPipeError traceback."""
    camp = tmp_path / "c.toml"
    camp.write_text('scenario = "hover"\nruns = 3\n[vary]\nseed = { sequence = 0 }\n')
    p = subprocess.Popen([sys.executable, "-m", "fcuemu.tools.cli", "campaign", str(camp), "--list"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # as `head -0` would: the reader is gone before the first line
    err = p.stderr.read().decode()
    p.wait(30)
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    assert p.returncode == 141
