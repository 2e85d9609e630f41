"""MAVLink 2 signing on a real vehicle: set up over a trusted link with `gcs signing setup`, then unsigned
commands rejected, signed ones accepted, a replayed frame rejected, the key kept across a restart; and a key
given on the command line. pymavlink signs on both sides."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

m = mavutil.mavlink
ARM = m.MAV_CMD_COMPONENT_ARM_DISARM


def gcs(url, *args, tmp, sysid, timeout=60.0):
    env = dict(os.environ, GCS_LOG_DIR=str(tmp / "logs"), GCS_SIGNING_KEY_FILE=str(tmp / "gcs.key"))
    for k in ("GCS_CONNECT", "GCS_SIGNING_KEY", "GCS_SYSID"):
        env.pop(k, None)
    return subprocess.run([sys.executable, "-m", "fcuemu.groundstation", "--connect", url, "--connect-timeout", "15",
                           "--sysid", str(sysid), "--json", *args], capture_output=True, text=True, timeout=timeout,
                          env=env)


class Client:
    """A raw pymavlink client on a vehicle's udpin endpoint; signs when given a key."""

    def __init__(self, port, sysid, key=None):
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190)
        self.sysid = sysid
        if key is not None:
            self.conn.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=lambda mav, mid: True)
        self.texts = []
        deadline = time.monotonic() + 15
        while True:  # say hello until the vehicle answers (udpin sends to whoever talked)
            assert time.monotonic() < deadline, "no heartbeat"
            self.conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            if self.recv("HEARTBEAT", 1.0) is not None:
                break

    def recv(self, mtype, timeout, cond=None):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = self.conn.recv_match(blocking=True, timeout=min(0.2, max(0.01, deadline - time.monotonic())))
            if msg is None or msg.get_srcSystem() != self.sysid or msg.get_srcComponent() != 1:
                continue
            if msg.get_type() == "STATUSTEXT":
                self.texts.append(msg.text)
            if msg.get_type() == mtype and (cond is None or cond(msg)):
                return msg
        return None

    def armed(self):
        hb = self.recv("HEARTBEAT", 3.0)
        assert hb is not None
        return bool(hb.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED)

    def frame(self, param1):
        """A signed (or unsigned) COMMAND_LONG arm/disarm, packed and sent; returns its bytes."""
        msg = m.MAVLink_command_long_message(self.sysid, 1, ARM, 0, param1, 0, 0, 0, 0, 0, 0)
        buf = msg.pack(self.conn.mav)
        self.conn.mav.seq = (self.conn.mav.seq + 1) % 256
        self.conn.write(buf)
        return buf

    def ack(self, timeout=2.0):
        return self.recv("COMMAND_ACK", timeout, lambda a: a.command == ARM)

    def wait_armable(self):
        assert self.recv("SYS_STATUS", 30, lambda s: s.onboard_control_sensors_health & m.MAV_SYS_STATUS_PREARM_CHECK)
        self.conn.mav.command_long_send(self.sysid, 1, m.MAV_CMD_REQUEST_MESSAGE, 0, m.MAVLINK_MSG_ID_HOME_POSITION,
                                        0, 0, 0, 0, 0, 0)
        assert self.recv("HOME_POSITION", 30) is not None

    def close(self):
        self.conn.close()


def test_signing_set_up_over_a_trusted_link_rejects_unsigned_and_replays_and_survives_a_restart(
        tmp_path, vehicle_run):
    running_vehicle = vehicle_run

    params = str(tmp_path / "vehicle.params.json")
    links = ["udpin:127.0.0.1:0;trusted", "udpin:127.0.0.1:0"]  # a cable stand-in, and the radio
    with running_vehicle(speed=2.0, params_file=params, mavlink=links) as v:
        trusted, radio = f"udpout:127.0.0.1:{v.link_port('extra0')}", v.link_port("extra1")
        # SETUP_SIGNING over the radio link is refused, with the reason.
        p = gcs(f"udpout:127.0.0.1:{radio}", "signing", "setup", tmp=tmp_path, sysid=v.sysid)
        assert p.returncode == 1, p.stdout + p.stderr
        assert "not a trusted link" in json.loads(p.stdout)["error"]
        p = gcs(trusted, "signing", "setup", tmp=tmp_path, sysid=v.sysid)
        assert p.returncode == 0, p.stdout + p.stderr
        doc = json.loads(p.stdout)
        key = bytes.fromhex((tmp_path / "gcs.key").read_text().strip())
        assert doc["fingerprint"] and os.path.exists(str(tmp_path / "vehicle.params.signing.json"))

        plain = Client(radio, v.sysid)  # no key: its heartbeats still get it the vehicle's stream
        plain.wait_armable()
        plain.frame(1)
        assert plain.ack(2.0) is None and not plain.armed()  # an unsigned arm: dropped
        # ... and counted: the vehicle says so (STATUSTEXT, at most every 5 s; maybe already seen above).
        assert any("rejected" in t for t in plain.texts) or \
            plain.recv("STATUSTEXT", 8.0, lambda s: "rejected" in s.text) is not None
        signed = Client(radio, v.sysid, key)
        arm_frame = signed.frame(1)
        ack = signed.ack(3.0)
        assert ack is not None and ack.result == m.MAV_RESULT_ACCEPTED and signed.armed()
        signed.frame(0)
        assert signed.ack(3.0).result == m.MAV_RESULT_ACCEPTED and not signed.armed()
        signed.conn.write(arm_frame)  # the very same signed frame again: a replay
        assert signed.ack(2.0) is None and not signed.armed()
        # `gcs link` shows the per-link signing statistics.
        p = gcs(f"udpout:127.0.0.1:{radio}", "link", "--duration", "1", tmp=tmp_path, sysid=v.sysid)
        sg = json.loads(p.stdout)["signing"]
        assert sg["enabled"] and sg["signed_from_vehicle"] > 10 and sg["unsigned_from_vehicle"] == 0
        plain.close()
        signed.close()
    # Restart on the same parameter file: the key is still there.
    with running_vehicle(speed=2.0, params_file=params, mavlink=links) as v:
        radio = v.link_port("extra1")
        p = gcs(f"udpout:127.0.0.1:{radio}", "--no-signing", "--retries", "1", "arm", tmp=tmp_path, sysid=v.sysid)
        assert p.returncode == 3, p.stdout + p.stderr  # no answer: unsigned commands are dropped
        signed = Client(radio, v.sysid, key)
        signed.wait_armable()
        p = gcs(f"udpout:127.0.0.1:{radio}", "arm", tmp=tmp_path, sysid=v.sysid)  # signs with the saved key
        assert p.returncode == 0, p.stdout + p.stderr
        p = gcs(f"udpout:127.0.0.1:{radio}", "disarm", tmp=tmp_path, sysid=v.sysid)
        assert p.returncode == 0, p.stdout + p.stderr
        signed.close()
        # And off again, over the trusted link.
        p = gcs(f"udpout:127.0.0.1:{v.link_port('extra0')}", "signing", "disable", tmp=tmp_path, sysid=v.sysid)
        assert p.returncode == 0, p.stdout + p.stderr
        assert not (tmp_path / "gcs.key").exists()
        p = gcs(f"udpout:127.0.0.1:{radio}", "param", "get", "NAV_DLL_ACT", tmp=tmp_path, sysid=v.sysid)
        assert p.returncode == 0, p.stdout + p.stderr


def test_a_signing_key_on_the_command_line(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=2.0, signing_key="a long passphrase for the test")
    url = f"udpout:127.0.0.1:{v.link_port('extra0')}"
    p = gcs(url, "--signing-key", "a long passphrase for the test", "param", "get", "COM_DL_LOSS_T",
            tmp=tmp_path, sysid=v.sysid)
    assert p.returncode == 0, p.stdout + p.stderr
    p = gcs(url, "--retries", "1", "param", "get", "COM_DL_LOSS_T", tmp=tmp_path, sysid=v.sysid)
    assert p.returncode == 3, p.stdout + p.stderr  # unsigned: never answered
    p = gcs(url, "--signing-key", "another passphrase", "--connect-timeout", "3", "status",
            tmp=tmp_path, sysid=v.sysid)
    assert p.returncode == 2 and "did not check" in json.loads(p.stdout)["error"]
