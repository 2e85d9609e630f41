"""Prestarted children (tools/launcher.py `prestart`, tools/child.py `PROGRAM -`): `fcuemu sitl` starts
the fcu's interpreter while it still checks its arguments; the next spawn adopts it with its arguments,
and one never adopted ends quietly, having done nothing a peer could see."""

import os
import subprocess
import sys
import time
import uuid

import pytest
from pymavlink import mavutil

from fcuemu.tools import launcher
from fcuemu.tools.child import PRELOAD
from fcuemu.tools.launcher import ProcessGroup
from fcuemu.tools.vehicle_spec import VehicleSpec, start_vehicle

from .test_campaign import tagged_processes


def test_the_next_spawn_adopts_the_prestarted_fcu_and_it_runs_with_the_arguments_it_was_handed():
    launcher.prestart("fcu")
    pid = launcher._prestarted["fcu"].pid
    group = ProcessGroup()
    try:
        v = start_vehicle(VehicleSpec(instance="auto", api_link=False, gcs_link=False, peer_timeout_s=5.0,
                                      mavlink=["udpin:127.0.0.1:0"]), group)
        assert group.children["fcu"].pid == pid and "fcu" not in launcher._prestarted
        assert list(v.fcu_ready["links"]) == ["extra0"]  # its arguments: no API or GCS link, one extra
        conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{v.link_port('extra0')}", source_system=250)
        try:
            deadline = time.monotonic() + 20.0
            hb = None
            while hb is None and time.monotonic() < deadline:
                conn.mav.heartbeat_send(6, 8, 0, 0, 0)  # the vehicle answers whoever sent to it
                hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=1.0)
            assert hb is not None and hb.autopilot == mavutil.mavlink.MAV_AUTOPILOT_PX4
        finally:
            conn.close()
    finally:
        group.stop()
        launcher._discard_prestarted()


@pytest.mark.parametrize("program", sorted(PRELOAD))
def test_a_prestarted_child_never_adopted_ends_quietly_at_end_of_file(program):
    launcher.prestart(program)
    proc = launcher._prestarted[program]
    launcher._discard_prestarted()  # what the launcher does at exit (after its preload: its imports work)
    assert proc.returncode == 0 and proc.stdout.read() == "" and not launcher._prestarted


def test_arguments_that_are_not_a_json_list_are_refused_in_one_line():
    p = subprocess.run([sys.executable, "-m", "fcuemu.tools.child", "fcu", "-"], input="--instance 3\n",
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.strip().splitlines() == ["tools.child: fcu -: stdin must carry a JSON list of arguments"]


def test_sitl_failing_its_checks_leaves_no_prestarted_child_behind():
    tag = uuid.uuid4().hex
    p = subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "sitl", "--instance", "auto", "--airframe", "nosuch"],
                       capture_output=True, text=True, timeout=60, env=dict(os.environ, FCUEMU_PRESTART_TAG=tag))
    assert p.returncode == 2 and p.stdout == ""
    assert len(p.stderr.strip().splitlines()) == 1 and "unknown airframe 'nosuch'" in p.stderr
    assert tagged_processes("FCUEMU_PRESTART_TAG", tag) == []
