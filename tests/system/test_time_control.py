"""Time control: pause a flying vehicle, step exactly N periods, run until a predicate, all deterministic."""

import socket
import sys
import time

import numpy as np
import pytest
from pymavlink import mavutil

from fcuemu.iolib.steplog import read
from fcuemu.iolib.wire import SIM_CONTROL_CMD, SIM_PAUSE, SIM_RUN, SIM_STEP
from fcuemu.tools.launcher import ProcessGroup
from fcuemu.tools.vehicle import SimVehicle, m


def _fly_to_hover(v):
    v.run_for(1.0)
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_ACCEPTED
    assert v.command(m.MAV_CMD_NAV_TAKEOFF) == m.MAV_RESULT_ACCEPTED


def test_step_run_until_and_identity_with_an_uninterrupted_run(tmp_path):
    with SimVehicle(seed=5, log_dir=str(tmp_path / "a")) as v:
        _fly_to_hover(v)
        t_up = v.run_until(lambda v: v.estimate()["alt_m"] > 1.5, timeout_s=15, chunk_periods=5)
        assert 1.0 < t_up < 6.0
        # Paused while flying: vehicle time does not move.
        t0 = v.request("SYSTEM_TIME").time_boot_ms
        assert v.request("SYSTEM_TIME").time_boot_ms == t0
        assert v.truth()["alt_m"] > 1.0
        v.step(37)  # exactly 37 x 4 ms
        assert v.request("SYSTEM_TIME").time_boot_ms - t0 == 37 * 4
        v.run_to(8_000_000)
        end_a = v.time_us
    with SimVehicle(seed=5, log_dir=str(tmp_path / "b")) as v:
        _fly_to_hover(v)
        v.run_to(8_000_000)
        assert v.time_us == end_a
    for name in ("sim_states.bin", "fcu_steps.bin"):
        a, b = read(str(tmp_path / "a" / name)), read(str(tmp_path / "b" / name))
        assert len(a["t_us"]) == len(b["t_us"]) == 2000
        for col in a:
            assert np.array_equal(a[col], b[col], equal_nan=True), f"{name}:{col}"


def test_set_speed_and_resume_keep_running():
    with SimVehicle(seed=1) as v:
        v.step(10)
        v.set_speed(2.0)
        v.resume()
        t = v.recv("SYSTEM_TIME", 5.0, lambda s: s.time_boot_ms > 400).time_boot_ms
        assert t > 400
        v.pause()
        assert v.time_us >= 400_000


def _client(v):
    """A plain pymavlink client on the vehicle's extra endpoint."""
    conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{v.link_port('extra0')}", source_system=245,
                                      source_component=190, dialect="common")
    conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert conn.wait_heartbeat(timeout=10) is not None
    return conn


def _time_control(conn, sysid, action, n=float("nan"), timeout_s=20.0):
    """SIM_CONTROL_CMD and its final ack's vehicle time (ms)."""
    conn.mav.command_long_send(sysid, 1, SIM_CONTROL_CMD, 0, action, n, float("nan"), 0, 0, 0, 0)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        if ack is not None and ack.command == SIM_CONTROL_CMD and ack.result != m.MAV_RESULT_IN_PROGRESS:
            assert ack.result == m.MAV_RESULT_ACCEPTED
            return ack.result_param2
    raise AssertionError(f"no final ack for time control action {action}")


def _truth_time_us(conn, sysid):
    conn.recv_match(type="HIL_STATE_QUATERNION", blocking=False)
    conn.mav.command_long_send(sysid, 1, m.MAV_CMD_REQUEST_MESSAGE, 0, m.MAVLINK_MSG_ID_HIL_STATE_QUATERNION,
                               0, 0, 0, 0, 0, 0)
    msg = conn.recv_match(type="HIL_STATE_QUATERNION", blocking=True, timeout=5)
    assert msg is not None
    return msg.time_usec


@pytest.mark.parametrize("speed", [1.0, 0.0])
def test_pause_reports_where_the_vehicle_stands_and_steps_are_exact(vehicle_factory, speed):
    """From a plain MAVLink client on a running vehicle: the pause's ack is the time the plant stands
    at (its truth says so too), and a step of N periods moves it by exactly N x 4 ms, every time."""
    v = vehicle_factory(speed=speed)
    conn = _client(v)
    try:
        for n in (250, 25, 1, 250) if speed else (250, 25, 1, 7, 250):
            _time_control(conn, v.sysid, SIM_RUN)
            time.sleep(0.05)  # let it run a little, paused wherever a cycle happens to be
            t0 = _time_control(conn, v.sysid, SIM_PAUSE)
            assert _truth_time_us(conn, v.sysid) == t0 * 1000
            t1 = _time_control(conn, v.sysid, SIM_STEP, float(n))
            assert t1 - t0 == 4 * n
            assert _truth_time_us(conn, v.sysid) == t1 * 1000
    finally:
        conn.close()


def test_a_time_control_command_sent_before_the_sim_has_the_fcu_waits_for_it():
    """A step commanded while the fcu still greets a simulator that is not there yet is carried out
    once the sim answers (the sim drops what an fcu it has not adopted sends: it must not be lost)."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    hil_port = probe.getsockname()[1]
    probe.close()
    token = "4242"
    child = [sys.executable, "-m", "fcuemu.tools.child"]
    group = ProcessGroup()
    conn = None
    try:
        group.spawn("fcu", child + ["fcu", "--instance", "7", "--hil", f"udpout:127.0.0.1:{hil_port}",
                                    "--pair-token", token, "--no-api-link", "--no-gcs-link",
                                    "--mavlink", "udp:127.0.0.1:0", "--state-dir", "none"])
        ready = group.wait_ready("fcu", 30.0)
        conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{ready['links']['extra0']['port']}",
                                          source_system=245, source_component=190, dialect="common")
        conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert conn.wait_heartbeat(timeout=10) is not None
        sysid = ready["sysid"]
        conn.mav.command_long_send(sysid, 1, SIM_CONTROL_CMD, 0, SIM_STEP, 5, float("nan"), 0, 0, 0, 0)
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=10)
        assert ack is not None and ack.command == SIM_CONTROL_CMD and ack.result == m.MAV_RESULT_IN_PROGRESS
        group.spawn("sim", child + ["sim", "--instance", "7", "--hil", f"udp:127.0.0.1:{hil_port}",
                                    "--pair-token", token, "--speed", "0", "--start-paused"])
        group.wait_ready("sim", 30.0)
        deadline = time.monotonic() + 20.0
        final = None
        while final is None and time.monotonic() < deadline:  # sent once: no client re-send helps here
            a = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
            if a is not None and a.command == SIM_CONTROL_CMD and a.result != m.MAV_RESULT_IN_PROGRESS:
                final = a
        assert final is not None, "the step commanded before the sim answered was lost"
        assert final.result == m.MAV_RESULT_ACCEPTED and final.result_param2 == 5 * 4
    finally:
        if conn is not None:
            conn.close()
        group.stop()
