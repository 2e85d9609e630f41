"""`gcs` one-shot commands, run as subprocesses against real vehicles (sim + fcu), as a script would.

Each test talks to its vehicle's extra endpoint (udpin:127.0.0.1:0 on the fcu side, so
`gcs --connect udpout:127.0.0.1:PORT`); nothing uses the fixed 14550, so tests run in
parallel. Every wait is on a condition (gcs waits for the vehicle's answer itself) and
bounded by a timeout.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time

from fcuemu.groundstation.files import planfile

DATA = os.path.join(os.path.dirname(__file__), "..", "groundstation", "data")
PLAN = os.path.join(DATA, "square.plan")
WPL = os.path.join(DATA, "triangle.waypoints")
FAST = 10.0  # speed factor for flights
QUICK_LANDING = {"MPC_LAND_SPEED": 1.5}  # m/s (default 0.7): shorter descents, same behaviour
IDLE = 3.0  # speed factor for tests that do not fly (less CPU for the parallel neighbour)


def gcs(url: str, *args, tmp, timeout: float = 60.0, json_doc: bool = False, sysid: int | None = None):
    """Run `gcs --connect URL ARGS...`; returns (returncode, stdout, stderr[, json document]).
    With `sysid`, `--sysid` skips the short listen for other vehicles (what a script that knows it does)."""
    env = dict(os.environ)
    env["GCS_LOG_DIR"] = str(tmp / "logs")
    env["GCS_HISTORY"] = str(tmp / "history")
    env.pop("GCS_CONNECT", None)
    env.pop("GCS_SYSID", None)
    argv = [sys.executable, "-m", "fcuemu.groundstation", "--connect", url, "--connect-timeout", "15"]
    if json_doc:
        argv.append("--json")
    if sysid is not None:
        argv += ["--sysid", str(sysid)]
    t0 = time.monotonic()
    p = subprocess.run(argv + list(args), capture_output=True, text=True, timeout=timeout, env=env,
                       cwd=os.path.dirname(os.path.dirname(os.path.dirname(__file__))))
    print(f"gcs {time.monotonic() - t0:5.2f} s wall: {' '.join(args)}")  # shown when a test fails
    if json_doc:
        lines = [ln for ln in p.stdout.splitlines() if ln.strip()]
        assert len(lines) == 1, f"expected one JSON document, got:\n{p.stdout}\nstderr:\n{p.stderr}"
        return p.returncode, p.stdout, p.stderr, json.loads(lines[0])
    return p.returncode, p.stdout, p.stderr


def url_of(v) -> str:
    return f"udpout:127.0.0.1:{v.link_port('extra0')}"


def ok(result):
    assert result[0] == 0, f"gcs failed (exit {result[0]}):\nstdout:\n{result[1]}\nstderr:\n{result[2]}"
    return result


# -- connection ---------------------------------------------------------------------------------
def test_gcs_no_vehicle_exits_2_with_a_clear_message(tmp_path):
    # A socket that never answers: bound, never read.
    silent = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    silent.bind(("127.0.0.1", 0))
    try:
        url = f"udpout:127.0.0.1:{silent.getsockname()[1]}"
        env_tmp = tmp_path
        p = subprocess.run([sys.executable, "-m", "fcuemu.groundstation", "--connect", url, "--connect-timeout", "1",
                            "status"], capture_output=True, text=True, timeout=30,
                           env={**os.environ, "GCS_LOG_DIR": str(env_tmp / "logs")})
        assert p.returncode == 2, p.stderr
        assert "no vehicle heard" in p.stderr and url in p.stderr
        p = subprocess.run([sys.executable, "-m", "fcuemu.groundstation", "--json", "--connect", url, "--connect-timeout",
                            "0.5", "arm"], capture_output=True, text=True, timeout=30,
                           env={**os.environ, "GCS_LOG_DIR": str(env_tmp / "logs")})
        doc = json.loads(p.stdout)
        assert p.returncode == 2 and doc["ok"] is False and doc["exit_code"] == 2 and "no vehicle" in doc["error"]
    finally:
        silent.close()


def test_gcs_usage_error_exits_64(tmp_path):
    p = subprocess.run([sys.executable, "-m", "fcuemu.groundstation", "takeoff", "high"], capture_output=True, text=True,
                       timeout=30)
    assert p.returncode == 64 and "gcs takeoff: argument alt: 'high' is not a number" in p.stderr
    assert p.stderr.count("\n") == 1 and "Traceback" not in p.stderr


def test_gcs_status_link_and_json(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=IDLE)
    url = url_of(v)
    rc, out, err = ok(gcs(url, "status", tmp=tmp_path))
    assert f"Vehicle {v.sysid}" in out and "AUTO.LOITER" in out and "disarmed" in out
    assert "Battery" in out and "GPS" in out and "rtt" in out
    rc, out, err, doc = gcs(url, "status", tmp=tmp_path, json_doc=True)
    assert rc == 0 and doc["ok"] and doc["command"] == "status"
    veh = doc["vehicle"]
    assert veh["sysid"] == v.sysid and veh["autopilot"] == "PX4" and veh["mode"] == "AUTO.LOITER"
    assert veh["armed"] is False and veh["landed"] is True and abs(veh["lat"] - 47.397742) < 1e-3
    assert doc["link"]["rtt_ms"] is not None and doc["link"]["rtt_ms"] < 500
    # --json after the command name works as well.
    rc, out, err, doc = gcs(url, "link", "--duration", "1.5", "--json", tmp=tmp_path, json_doc=True)
    assert rc == 0
    rates = doc["rates_hz"]
    assert rates["HEARTBEAT"] > 0.5 and rates["ATTITUDE"] > rates["HEARTBEAT"]
    assert doc["rtt"]["samples"] >= 3 and doc["received"] > 20
    # watch in a pipe: frames one after another, separated by ---
    rc, out, err = ok(gcs(url, "watch", "--count", "2", "--interval", "0.2", tmp=tmp_path))
    assert out.count("---\n") == 2 and out.count("Battery") == 2
    # a condition that already holds returns at once; one that cannot hold times out with exit 3
    ok(gcs(url, "wait", "landed", "mode=HOLD", "prearm_ok", "--timeout", "10", tmp=tmp_path))
    rc, out, err = gcs(url, "wait", "alt>50", "--timeout", "1", tmp=tmp_path)
    assert rc == 3 and "alt>50" in err and "now alt=" in err


# -- refusals --------------------------------------------------------------------------------
def test_gcs_refused_commands_exit_1_with_result_and_reason(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=IDLE)
    url = url_of(v)
    ok(gcs(url, "mission", "clear", tmp=tmp_path))
    rc, out, err = gcs(url, "mode", "AUTO.MISSION", tmp=tmp_path)
    assert rc == 1, err
    assert "TEMPORARILY_REJECTED" in err and "no mission" in err
    rc, out, err, doc = gcs(url, "takeoff", "5", tmp=tmp_path, json_doc=True)
    assert rc == 1 and doc["ok"] is False and doc["exit_code"] == 1
    assert doc["result_name"] in ("TEMPORARILY_REJECTED", "DENIED") and "not armed" in doc["reason"]
    assert doc["command"] == "takeoff" and doc["command_name"] == "NAV_TAKEOFF"
    rc, out, err = gcs(url, "mission", "start", tmp=tmp_path)
    assert rc == 1 and "no mission" in err.lower()
    rc, out, err = gcs(url, "mode", "NOSUCHMODE", tmp=tmp_path)
    assert rc == 64 and "unknown flight mode" in err


# -- flying -------------------------------------------------------------------------------------
def test_gcs_arm_takeoff_modes_goto_land_log_and_plot(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=FAST, param_set=QUICK_LANDING)
    url = url_of(v)
    rc, out, err, doc = gcs(url, "arm", tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 0 and doc["armed"] is True and doc["ack"]["result_name"] == "ACCEPTED", err
    tlog = tmp_path / "takeoff.tlog"
    rc, out, err, doc = gcs(url, "--tlog", str(tlog), "takeoff", "5", "--wait", tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 0, err
    assert doc["alt"] > 4.4 and doc["mode"] == "AUTO.LOITER"
    ok(gcs(url, "wait", "alt>4.5", "mode=AUTO.LOITER", "in_air", "--timeout", "20", tmp=tmp_path, sysid=v.sysid))
    # A manual mode without sticks is refused; the mode stays.
    rc, out, err = gcs(url, "mode", "POSCTL", tmp=tmp_path, sysid=v.sysid)
    assert rc == 1 and "manual control" in err.lower()
    rc, out, err = ok(gcs(url, "goto", "--ned", "6", "-3", "-7", "--wait", "--wait-timeout", "60", tmp=tmp_path, sysid=v.sysid))
    assert "arrived" in out
    rc, out, err, doc = gcs(url, "status", tmp=tmp_path, sysid=v.sysid, json_doc=True)
    veh = doc["vehicle"]
    assert abs(veh["alt"] - 7.0) < 0.7 and abs(veh["home_dist"] - 6.7) < 1.5
    # goto LAT LON ALT (above home): back over home, lower
    ok(gcs(url, "goto", str(veh["home_lat"]), str(veh["home_lon"]), "4", "--wait", "--wait-timeout", "60",
           tmp=tmp_path, sysid=v.sysid))
    rc, out, err, doc = gcs(url, "status", tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert doc["vehicle"]["home_dist"] < 1.5 and abs(doc["vehicle"]["alt"] - 4.0) < 0.7
    ok(gcs(url, "mode", "AUTO.RTL", tmp=tmp_path, sysid=v.sysid))
    ok(gcs(url, "hold", tmp=tmp_path, sysid=v.sysid))
    rc, out, err, doc = gcs(url, "land", "--wait", "--disarmed", "--wait-timeout", "90", tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 0 and doc["landed"] is True and doc["armed"] is False, err

    # The session log is a pymavlink tlog (what mavlogdump reads) with both directions in it.
    from pymavlink import mavutil

    mlog = mavutil.mavlink_connection(str(tlog))
    types, sources = set(), set()
    while True:
        m = mlog.recv_match()
        if m is None:
            break
        types.add(m.get_type())
        sources.add(m.get_srcSystem())
    assert {"HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT", "COMMAND_LONG", "COMMAND_ACK"} <= types
    assert {v.sysid, 255} <= sources
    # `gcs log last` finds the newest session log; logs land in GCS_LOG_DIR.
    rc, out, err = ok(gcs(url, "log", "last", tmp=tmp_path, sysid=v.sysid))
    assert out.strip().startswith(str(tmp_path / "logs"))
    png = tmp_path / "climb.png"
    rc, out, err = ok(gcs(url, "plot", str(tlog), "ATTITUDE.roll", "GLOBAL_POSITION_INT.relative_alt",
                          "-o", str(png), tmp=tmp_path, sysid=v.sysid))
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000
    rc, out, err = gcs(url, "plot", str(tlog), "ATTITUDE.nosuchfield", "-o", str(png), tmp=tmp_path, sysid=v.sysid)
    assert rc == 5 and "no field" in err


# -- missions ---------------------------------------------------------------------------------------
def test_gcs_mission_upload_download_round_trip_both_formats(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=IDLE)
    url = url_of(v)
    for src, ext in ((PLAN, ".plan"), (WPL, ".waypoints")):
        original = planfile.load(src)
        rc, out, err, doc = gcs(url, "mission", "upload", src, tmp=tmp_path, sysid=v.sysid, json_doc=True)
        assert rc == 0 and doc["count"] == len(original), err
        back = tmp_path / f"back{ext}"
        rc, out, err, doc = gcs(url, "mission", "download", str(back), tmp=tmp_path, sysid=v.sysid, json_doc=True)
        assert rc == 0 and doc["count"] == len(original), err
        got = planfile.load(str(back))
        assert got.same_items(original), f"{src}: round trip changed the mission:\n{back.read_text()}"
        assert got.home is not None and abs(got.home[0] - 47.397742) < 1e-3  # the vehicle's home
        rc, out, err, doc = gcs(url, "mission", "status", tmp=tmp_path, sysid=v.sysid, json_doc=True)
        assert rc == 0 and doc["total"] == len(original) and doc["state"] == "NOT_STARTED"
    # Cross-format: the .plan's mission written as WPL and read back is the same mission.
    ok(gcs(url, "mission", "upload", PLAN, "--verify", tmp=tmp_path, sysid=v.sysid))
    ok(gcs(url, "mission", "download", str(tmp_path / "as.waypoints"), tmp=tmp_path, sysid=v.sysid))
    assert planfile.load(str(tmp_path / "as.waypoints")).same_items(planfile.load(PLAN))
    rc, out, err = ok(gcs(url, "mission", "clear", tmp=tmp_path, sysid=v.sysid))
    rc, out, err, doc = gcs(url, "mission", "download", tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 0 and doc["count"] == 0
    rc, out, err = gcs(url, "mission", "upload", str(tmp_path / "missing.plan"), tmp=tmp_path, sysid=v.sysid)
    assert rc == 5 and "cannot read" in err


def test_gcs_mission_flown_to_completion(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=FAST, param_set=QUICK_LANDING)
    url = url_of(v)
    ok(gcs(url, "mission", "upload", WPL, tmp=tmp_path, sysid=v.sysid))
    ok(gcs(url, "arm", tmp=tmp_path, sysid=v.sysid))
    rc, out, err, doc = gcs(url, "mission", "start", "--wait", "--wait-timeout", "90", tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 0, err
    assert doc["mission_state"] == "COMPLETE"
    ok(gcs(url, "wait", "landed", "--timeout", "60", tmp=tmp_path, sysid=v.sysid))


# -- parameters ------------------------------------------------------------------------------------
def test_gcs_param_get_set_save_load_diff(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=IDLE)
    url = url_of(v)
    rc, out, err, doc = gcs(url, "param", "get", "MIS_TAKEOFF_ALT", "NAV_DLL_ACT", tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 0 and doc["types"] == {"MIS_TAKEOFF_ALT": "REAL32", "NAV_DLL_ACT": "INT32"}
    alt0, dll0 = doc["params"]["MIS_TAKEOFF_ALT"], doc["params"]["NAV_DLL_ACT"]
    assert isinstance(dll0, int)  # bytewise INT32 decoded as an integer, not a denormal float
    saved = tmp_path / "vehicle.params"
    rc, out, err, doc = gcs(url, "param", "save", str(saved), tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 0 and doc["count"] > 50
    assert "\tNAV_DLL_ACT\t" in saved.read_text()
    rc, out, err, doc = gcs(url, "param", "list", "MIS_", tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 0 and "MIS_TAKEOFF_ALT" in doc["params"] and all(k.startswith("MIS_") for k in doc["params"])
    # set: a float and an integer, read back
    rc, out, err, doc = gcs(url, "param", "set", "MIS_TAKEOFF_ALT", "3.75", tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 0 and doc["value"] == 3.75 and doc["previous"] == alt0
    new_dll = 1 if dll0 != 1 else 3
    ok(gcs(url, "param", "set", "NAV_DLL_ACT", str(new_dll), tmp=tmp_path, sysid=v.sysid))
    rc, out, err = ok(gcs(url, "param", "get", "NAV_DLL_ACT", "MIS_TAKEOFF_ALT", tmp=tmp_path, sysid=v.sysid))
    assert f"NAV_DLL_ACT = {new_dll}" in out and "MIS_TAKEOFF_ALT = 3.75" in out
    # refusals: out of range (vehicle keeps its value, says why), unknown name, not an integer
    rc, out, err = gcs(url, "param", "set", "NAV_DLL_ACT", "99", tmp=tmp_path, sysid=v.sysid)
    assert rc == 1 and "range" in err, err
    rc, out, err = gcs(url, "param", "set", "NO_SUCH_PARAM", "1", tmp=tmp_path, sysid=v.sysid)
    assert rc == 1 and "NO_SUCH_PARAM" in err
    rc, out, err = gcs(url, "param", "set", "NAV_DLL_ACT", "1.5", tmp=tmp_path, sysid=v.sysid)
    assert rc == 64 and "not an integer" in err
    # diff against the saved file: exactly the two we changed (exit 1, like diff)
    rc, out, err, doc = gcs(url, "param", "diff", str(saved), tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 1 and sorted(d["name"] for d in doc["differences"]) == ["MIS_TAKEOFF_ALT", "NAV_DLL_ACT"]
    # load puts them back; diff is then clean
    rc, out, err, doc = gcs(url, "param", "load", str(saved), tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 0 and sorted(c["name"] for c in doc["changed"]) == ["MIS_TAKEOFF_ALT", "NAV_DLL_ACT"], err
    rc, out, err, doc = gcs(url, "param", "diff", str(saved), tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert rc == 0 and doc["differences"] == []
    rc, out, err, doc = gcs(url, "param", "get", "MIS_TAKEOFF_ALT", "NAV_DLL_ACT", tmp=tmp_path, sysid=v.sysid, json_doc=True)
    assert doc["params"] == {"MIS_TAKEOFF_ALT": alt0, "NAV_DLL_ACT": dll0}


# -- several vehicles on one link ----------------------------------------------------------------------
def _free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def test_gcs_several_vehicles_listed_and_chosen_by_sysid(vehicle_factory, tmp_path):
    port = _free_udp_port()
    extra = [f"udpout:127.0.0.1:{port}"]
    a = vehicle_factory(speed=2.0, mavlink=extra)
    b = vehicle_factory(speed=2.0, mavlink=extra)
    assert a.sysid != b.sysid
    url = f"udpin:127.0.0.1:{port}"
    rc, out, err = gcs(url, "status", tmp=tmp_path)
    assert rc == 2 and "--sysid" in err
    assert f"sysid {a.sysid}" in err and f"sysid {b.sysid}" in err
    rc, out, err, doc = gcs(url, "--sysid", str(b.sysid), "status", tmp=tmp_path, json_doc=True)
    assert rc == 0 and doc["vehicle"]["sysid"] == b.sysid
    rc, out, err = gcs(url, "--sysid", "77", "--connect-timeout", "1", "status", tmp=tmp_path)
    assert rc == 2 and "77" in err


def test_gcs_nsh_runs_lines_in_the_vehicles_mavlink_shell(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=IDLE)
    rc, out, err, doc = gcs(url_of(v), "nsh", "ver hw", "param set NAV_DLL_ACT 2", "no-such-command", tmp=tmp_path,
                            json_doc=True, sysid=v.sysid)
    assert rc == 0 and doc["ok"], err
    outputs = [c["output"] for c in doc["commands"]]
    assert outputs == ["HW arch: FCUEMU_SITL", "NAV_DLL_ACT: curr: 0 -> new: 2", "nsh: no-such-command: command not found"]
    rc, out, err = ok(gcs(url_of(v), "param", "get", "NAV_DLL_ACT", tmp=tmp_path, sysid=v.sysid))
    assert "NAV_DLL_ACT = 2" in out
