"""`gcs` over the other transports (TCP, a serial line) and its packet-loss measurement on a real vehicle."""

import os
import subprocess
import sys

from fcuemu.tools.launcher import ProcessGroup


def run(url, *args, tmp):
    env = dict(os.environ, GCS_LOG_DIR=str(tmp / "logs"))
    return subprocess.run([sys.executable, "-m", "fcuemu.groundstation", "--connect", url, "--connect-timeout", "15",
                           "--json", *args], capture_output=True, text=True, timeout=60, env=env)


def test_gcs_over_tcp(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=2.0, mavlink=["tcpin:127.0.0.1:0"])
    p = run(f"tcp:127.0.0.1:{v.link_port('extra0')}", "param", "get", "NAV_DLL_ACT", tmp=tmp_path)
    assert p.returncode == 0, p.stderr
    assert '"NAV_DLL_ACT"' in p.stdout


def test_gcs_over_a_serial_line_with_baud(vehicle_factory, tmp_path):
    with ProcessGroup() as g:
        g.spawn("vserial", [sys.executable, "-m", "fcuemu.tools.child", "vserial", "--baud", "115200", "--rate-scale", "1"])
        pair = g.wait_ready("vserial", 20)
        v = vehicle_factory(speed=1.0, mavlink=[f"serial:{pair['b']}:115200"])
        p = run(f"{pair['a']}:115200", "status", tmp=tmp_path)
        assert p.returncode == 0, p.stderr
        assert f'"sysid": {v.sysid}' in p.stdout
        p = run(f"serial:{pair['a']}:115200", "mission", "status", tmp=tmp_path)
        assert p.returncode == 0, p.stderr


def test_gcs_link_measures_loss_from_the_vehicles_sequence_numbers(vehicle_factory, tmp_path):
    import json

    v = vehicle_factory(speed=2.0)
    p = run(f"udpout:127.0.0.1:{v.link_port('extra0')}", "link", "--duration", "1.5", tmp=tmp_path)
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["seq_stuck"] is False and doc["loss_pct"] == 0.0 and doc["received"] > 20
