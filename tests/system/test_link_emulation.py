"""The communication link for real: missions over a lossy link and a 57600-baud serial radio, command traffic
under default telemetry, the data-link-loss failsafe through a link taken down, determinism from the seed.

Every wait is on a condition and bounded; times are printed (pytest -s shows them).
"""

from __future__ import annotations

import os
import pathlib
import socket
import subprocess
import sys
import threading
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from protocol_link import Link, m  # noqa: E402

LINK_CONTROL = 31012
AUTO, LOITER, RTL = 4, 3, 5
REAL32, INT32 = m.MAV_PARAM_TYPE_REAL32, m.MAV_PARAM_TYPE_INT32
HOME = (47.397742, 8.545594)


def _mode(main, sub=0):
    return (main << 16) | (sub << 24)


def gcs(url, *args, tmp, sysid, timeout=120.0):
    env = dict(os.environ, GCS_LOG_DIR=str(tmp / "logs"), GCS_SIGNING_KEY_FILE=str(tmp / "no.key"))
    env.pop("GCS_CONNECT", None)
    env.pop("GCS_SIGNING_KEY", None)
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, "-m", "fcuemu.groundstation", "--connect", url, "--connect-timeout", "15",
                        "--sysid", str(sysid), *args], capture_output=True, text=True, timeout=timeout, env=env)
    return p, time.monotonic() - t0


def write_mission(path, n):
    """A QGC WPL 110 file: home (line 0, not uploaded), a takeoff and n - 1 waypoints around home."""
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME[0]}\t{HOME[1]}\t488\t1"]
    lines.append(f"1\t0\t3\t22\t0\t0\t0\t0\t{HOME[0]}\t{HOME[1]}\t10\t1")
    for i in range(2, n + 1):
        lines.append(f"{i}\t0\t3\t16\t0\t1\t0\t0\t{HOME[0] + 1e-5 * i:.7f}\t{HOME[1] + 2e-5 * (i % 5):.7f}\t{10 + i}\t1")
    path.write_text("\n".join(lines) + "\n")


def _same_mission(a, b):
    from fcuemu.groundstation.files import planfile

    ma, mb = planfile.load(str(a)), planfile.load(str(b))
    assert len(ma.items) == len(mb.items)
    for x, y in zip(ma.items, mb.items):
        assert (x.command, x.frame) == (y.command, y.frame)
        assert abs(x.x - y.x) < 1e-6 and abs(x.y - y.y) < 1e-6 and abs(x.z - y.z) < 1e-3


def _mission_round_trip(url, tmp, label, sysid, n=12, retries=None):
    plan = tmp / f"{label}.waypoints"
    back = tmp / f"{label}-back.waypoints"
    write_mission(plan, n)
    extra = ["--retries", str(retries)] if retries else []
    p, t_up = gcs(url, *extra, "mission", "upload", str(plan), tmp=tmp, sysid=sysid)
    assert p.returncode == 0, p.stderr
    p, t_down = gcs(url, *extra, "mission", "download", str(back), tmp=tmp, sysid=sysid)
    assert p.returncode == 0, p.stderr
    _same_mission(plan, back)
    print(f"\n{label}: mission of {n} items uploaded in {t_up:.2f} s, downloaded in {t_down:.2f} s "
          "(wall, each including gcs start-up and connection)")
    return t_up, t_down


def test_mission_round_trip_over_a_link_with_20_percent_loss(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=1.0, mavlink=["udpin:127.0.0.1:0;loss=0.2,latency=20ms"])
    _mission_round_trip(f"udpout:127.0.0.1:{v.link_port('extra0')}", tmp_path, "20% loss each way", v.sysid,
                        retries=10)


def test_mission_round_trip_over_a_57600_baud_serial_radio(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=1.0, gcs_serial_baud=57600)
    assert v.gcs_device and v.fcu_ready["links"]["gcs"]["url"].endswith(";baud=57600,radio=1")
    _mission_round_trip(f"{v.gcs_device}:57600", tmp_path, "57600-baud serial radio", v.sysid)


def test_at_57600_baud_commands_get_through_while_default_telemetry_runs(vehicle_factory):
    from pymavlink import mavutil

    v = vehicle_factory(speed=1.0, gcs_serial_baud=57600)
    conn = mavutil.mavlink_connection(v.gcs_device, baud=57600, source_system=255, source_component=190)
    try:
        conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, m.MAV_STATE_ACTIVE)
        assert conn.wait_heartbeat(timeout=10) is not None
        counts, nbytes, radio, acks, rtts = {}, 0, [], 0, []
        t0 = time.monotonic()
        next_cmd = t0 + 0.5
        sent_at = None
        while time.monotonic() - t0 < 8.0:
            now = time.monotonic()
            if sent_at is None and now >= next_cmd:  # one command every 0.5 s, waiting for its ACK
                conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, m.MAV_STATE_ACTIVE)
                conn.mav.command_long_send(v.sysid, 1, m.MAV_CMD_REQUEST_MESSAGE, 0, m.MAVLINK_MSG_ID_SYSTEM_TIME,
                                           0, 0, 0, 0, 0, 0)
                sent_at = now
            msg = conn.recv_match(blocking=True, timeout=0.05)
            if msg is None:
                continue
            t = msg.get_type()
            if t == "BAD_DATA":
                continue
            nbytes += len(msg.get_msgbuf())
            counts[t] = counts.get(t, 0) + 1
            if t == "RADIO_STATUS":
                radio.append(msg)
            if t == "COMMAND_ACK" and msg.command == m.MAV_CMD_REQUEST_MESSAGE and sent_at is not None:
                assert msg.result == m.MAV_RESULT_ACCEPTED
                acks += 1
                rtts.append(time.monotonic() - sent_at)
                sent_at, next_cmd = None, time.monotonic() + 0.5
        dur = time.monotonic() - t0
    finally:
        conn.close()
    share = nbytes / dur / 5760.0
    assert acks >= 10 and max(rtts) < 0.5, (acks, rtts)
    assert counts.get("HEARTBEAT", 0) >= 6 and counts.get("ATTITUDE", 0) / dur > 12  # full default rates
    assert radio and min(r.txbuf for r in radio) > 50  # the radio's buffer never filled
    assert share < 0.6
    print(f"\n57600 baud: {share * 100:.0f} % of the line used ({nbytes / dur:.0f} B/s of 5760), "
          f"{acks} commands acked in {1e3 * min(rtts):.0f}..{1e3 * max(rtts):.0f} ms, "
          f"HEARTBEAT {counts['HEARTBEAT'] / dur:.2f} Hz, ATTITUDE {counts['ATTITUDE'] / dur:.1f} Hz, "
          f"radio txbuf >= {min(r.txbuf for r in radio)} % free")


def _set(link, name, value, ptype):
    import struct

    raw = struct.unpack("<f", struct.pack("<i", value))[0] if ptype == INT32 else value
    link.param_set(name, raw, ptype)
    echo = link.expect("PARAM_VALUE", 10.0, lambda p: p.param_id == name)
    assert echo.param_value == raw, f"{name} refused"


class Heartbeats(threading.Thread):
    """A ground station's 4 Hz wall-clock heartbeat (1 Hz of vehicle time at speed 4), whatever the test waits on."""

    def __init__(self, link):
        super().__init__(daemon=True)
        self.link, self.stop = link, threading.Event()

    def run(self):
        while not self.stop.wait(0.25):
            self.link.heartbeat()


def test_link_down_longer_than_com_dl_loss_t_in_flight_returns_and_the_user_takes_back_control(vehicle_factory):
    # extra0: the ground station's (emulated) link; extra1: a second, plain link that watches and controls.
    # No link to 14550: a ground station listening there (another session) would answer with its heartbeats.
    v = vehicle_factory(speed=4.0, mavlink=["udpin:127.0.0.1:0;ideal", "udpin:127.0.0.1:0"], gcs_link=False)
    gcs_link = Link(v.link_port("extra0"))
    ctl = Link(v.link_port("extra1"), sysid=250, compid=191)
    hb = Heartbeats(gcs_link)
    hb.start()
    try:
        _set(gcs_link, "COM_DL_LOSS_T", 5.0, REAL32)
        _set(gcs_link, "NAV_DLL_ACT", 2, INT32)  # Return
        _set(gcs_link, "RTL_RETURN_ALT", 20.0, REAL32)  # still climbing when the link is back
        _set(gcs_link, "MIS_TAKEOFF_ALT", 4.0, REAL32)
        ctl.wait_armable(30.0)
        assert gcs_link.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1, timeout=5).result == 0
        assert gcs_link.command(m.MAV_CMD_NAV_TAKEOFF, timeout=5).result == 0
        ctl.expect("HEARTBEAT", 30.0, lambda h: h.get_srcComponent() == 1 and h.custom_mode == _mode(AUTO, LOITER)
                   and h.base_mode & 128, "Hold after the takeoff")
        index = list(v.fcu_ready["links"]).index("extra0")  # the fcu's link number, as COMMAND 31012 wants it
        ack = ctl.command(LINK_CONTROL, 1, index, 8.0)  # down for 8 vehicle seconds
        assert ack.result == m.MAV_RESULT_ACCEPTED
        t_down = ctl.last_boot_ms
        # Wall-clock bounds are generous (a loaded CI machine slows lockstep); the checks are in vehicle time.
        ctl.expect("HEARTBEAT", 30.0, lambda h: h.get_srcComponent() == 1 and h.custom_mode == _mode(AUTO, RTL),
                   "RTL after the data link loss")
        dt = (ctl.last_boot_ms - t_down) / 1000.0
        # The last heartbeat through came about one heartbeat period (1 vehicle s) before the link went down,
        # more when the heartbeat thread is starved on a loaded machine (the vehicle runs on meanwhile);
        # never later than COM_DL_LOSS_T after the link went down.
        assert 3.0 <= dt <= 6.5, f"RTL {dt:.2f} vehicle s after the link went down (COM_DL_LOSS_T 5 s)"
        ctl.text("Connection to ground station lost")
        ctl.text("Data link regained", 30.0)
        t_back = ctl.last_boot_ms
        assert 7.5 <= (t_back - t_down) / 1000.0 <= 9.5
        # The link is back, the vehicle stays in RTL until the user says otherwise ...
        ctl.expect("HEARTBEAT", 15.0, lambda h: h.get_srcComponent() == 1 and ctl.last_boot_ms > t_back + 1500)
        still = ctl.expect("HEARTBEAT", 10.0, lambda h: h.get_srcComponent() == 1)
        assert still.custom_mode == _mode(AUTO, RTL) and still.base_mode & 128
        # ... who takes it back over the link that was lost.
        ack = gcs_link.command(m.MAV_CMD_DO_SET_MODE, m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, AUTO, LOITER, timeout=10)
        assert ack.result == m.MAV_RESULT_ACCEPTED
        ctl.expect("HEARTBEAT", 15.0, lambda h: h.get_srcComponent() == 1 and h.custom_mode == _mode(AUTO, LOITER),
                   "Hold on the user's command")
        print(f"\nlink down at {t_down / 1000:.1f} s (vehicle): RTL after {dt:.2f} s, link back after "
              f"{(t_back - t_down) / 1000:.2f} s, Hold again only on the user's command")
    finally:
        hb.stop.set()
        gcs_link.close()
        ctl.close()


def _delivered(running_vehicle, seed, tmp, spec="loss=0.3,burst=2,latency=40ms,jitter=20ms,baud=57600"):
    """(msgid, seq) of every frame that reached a listener through an emulated udpout link, up to 5 vehicle s."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.5)
    port = sock.getsockname()[1]
    rx = m.MAVLink(None)
    rx.robust_parsing = True
    out = []
    try:
        with running_vehicle(speed=0.0, seed=seed, duration_s=8.0, mavlink=[f"udpout:127.0.0.1:{port};{spec}"],
                             api_link=False, gcs_link=False):
            deadline = time.monotonic() + 60.0
            done = False
            while not done and time.monotonic() < deadline:
                try:
                    data = sock.recv(65535)
                except socket.timeout:
                    continue
                for msg in rx.parse_buffer(data) or []:
                    if msg.get_type() == "BAD_DATA" or msg.get_srcComponent() != 1:
                        continue
                    tb = getattr(msg, "time_boot_ms", None)
                    if tb is not None and tb > 5000:
                        done = True
                        break
                    out.append((msg.get_msgId(), msg.get_seq()))
            assert done, "the vehicle did not reach 5 s"
    finally:
        sock.close()
    return out


def test_lockstep_emulation_is_deterministic_from_the_seed(tmp_path, vehicle_run):
    a = _delivered(vehicle_run, 11, tmp_path)
    b = _delivered(vehicle_run, 11, tmp_path)
    c = _delivered(vehicle_run, 12, tmp_path)
    assert len(a) > 100
    assert a == b, "same seed, same frames through the link"
    assert a != c
    seqs = [s for _, s in a]
    lost = sum((s2 - s1 - 1) % 256 for s1, s2 in zip(seqs, seqs[1:]))
    print(f"\nseed 11: {len(a)} frames delivered and {lost} lost in 5 vehicle s, identical in two runs; seed 12 differs")


def test_mavsdk_flies_commands_over_the_serial_radio(vehicle_factory):
    import asyncio

    import pytest

    pytest.importorskip("mavsdk.asyncio")
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    v = vehicle_factory(speed=1.0, gcs_serial_baud=57600)

    async def session():
        cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(cfg) as mav:
            await mav.add_any_connection(f"serial://{v.gcs_device}:57600")
            t0 = time.monotonic()
            system = await mav.first_autopilot(timeout_s=15.0)
            assert system is not None, "no autopilot over the serial radio"
            tel, act = TelemetryAsync(system), ActionAsync(system)
            async for h in tel.subscribe_health():
                if h.is_armable and h.is_home_position_ok:
                    break
            await act.arm()
            async for armed in tel.subscribe_armed():
                if armed:
                    break
            await act.disarm()
            async for armed in tel.subscribe_armed():
                if not armed:
                    break
            return time.monotonic() - t0

    elapsed = asyncio.run(asyncio.wait_for(session(), timeout=60))
    print(f"\nmavsdk over serial:///dev/pts/N:57600: connected, armed and disarmed in {elapsed:.2f} s")
