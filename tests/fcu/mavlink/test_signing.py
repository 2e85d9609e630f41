"""MAVLink 2 signing on the vehicle side (fcu/mavlink/signing.py): policy, counting, replays, persistence.

pymavlink does the signing and the checks; these tests drive the vehicle's endpoints with frames a
ground station would send (signed with pymavlink too) and look at what gets through.
"""

import json
import os
import stat

import pytest

from fcuemu.fcu.mavlink.dialect import mavlink as m
from fcuemu.fcu.mavlink.endpoint import Endpoint
from fcuemu.fcu.mavlink.signing import VehicleSigning, fingerprint, key_from_text, timestamp_now

KEY = bytes(range(32))
NOW = timestamp_now()  # 10 us units since 2015: a ground station's clock
MINUTE = 6_000_000
OTHER = bytes(32 - i for i in range(32))


class Sink:
    kind = "udpin"

    def __init__(self):
        self.out = []

    def send(self, data):
        self.out.append(data)

    def recv(self):
        return b""


def gcs(key=None, ts=None):
    g = m.MAVLink(None, srcSystem=255, srcComponent=190)
    if key is not None:
        g.signing.secret_key = key
        g.signing.sign_outgoing = True
        g.signing.link_id = 3
        g.signing.timestamp = timestamp_now() if ts is None else ts
    return g


def pack(g, msg):
    buf = msg.pack(g)
    g.seq = (g.seq + 1) & 0xFF
    return buf


def arm():
    return m.MAVLink_command_long_message(1, 1, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)


def heartbeat():
    return m.MAVLink_heartbeat_message(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)


def vehicle(tmp_path=None, key_text=None, trusted=False):
    ep = Endpoint("gcs", Sink(), 1)
    sg = VehicleSigning(str(tmp_path / "v.signing.json") if tmp_path else None, key_text)
    sg.attach(ep, 1, trusted)
    return ep, sg


def types(msgs):
    return [x.get_type() for x in msgs]


def test_keys_from_hex_or_passphrase():
    assert key_from_text(KEY.hex()) == KEY
    assert key_from_text("correct horse") == __import__("hashlib").sha256(b"correct horse").digest()
    assert len(fingerprint(KEY)) == 8


def test_without_a_key_everything_passes_and_nothing_is_signed():
    ep, sg = vehicle()
    assert types(ep.parse(pack(gcs(), arm()) + pack(gcs(KEY), arm()))) == ["COMMAND_LONG", "COMMAND_LONG"]
    ep.send(heartbeat())
    assert ep.transport.out[-1][2] & m.MAVLINK_IFLAG_SIGNED == 0
    assert not sg.signed_here(ep)


def test_signed_accepted_unsigned_rejected_heartbeat_and_radio_status_allowed():
    ep, sg = vehicle(key_text=KEY.hex())
    g, plain = gcs(KEY), gcs()
    got = ep.parse(pack(plain, arm()))
    assert got == [] and ep.stats.rx_rejected == 1 and ep.stats.rx_bad == 0  # rejected, not garbage
    got = ep.parse(pack(g, arm()))
    assert types(got) == ["COMMAND_LONG"] and got[0]._signed
    radio = m.MAVLink(None, srcSystem=51, srcComponent=68)
    got = ep.parse(pack(plain, heartbeat()) + pack(radio, m.MAVLink_radio_status_message(200, 190, 90, 40, 40, 0, 0)))
    assert types(got) == ["HEARTBEAT", "RADIO_STATUS"]
    st = sg.stats(ep)
    assert st["signed_ok"] == 1 and st["unsigned_accepted"] == 2 and st["rejected"] == 1 and st["signing"]
    # What the vehicle sends is signed, and a ground station with the key verifies it.
    ep.send(heartbeat())
    rx = gcs(KEY)
    msg = rx.parse_char(ep.transport.out[-1])
    assert msg.get_type() == "HEARTBEAT" and msg._signed


def test_a_replay_or_a_wrong_key_is_rejected_even_for_a_heartbeat():
    ep, sg = vehicle(key_text=KEY.hex())
    g = gcs(KEY)
    frame = pack(g, arm())
    assert types(ep.parse(frame)) == ["COMMAND_LONG"]
    assert ep.parse(frame) == []  # the same bytes again: an old timestamp
    assert ep.parse(pack(gcs(OTHER), arm())) == [] and ep.parse(pack(gcs(OTHER), heartbeat())) == []
    assert ep.stats.rx_rejected == 3 and sg.stats(ep)["bad_signature"] == 3
    assert types(ep.parse(pack(g, arm()))) == ["COMMAND_LONG"]  # the genuine stream goes on


def test_a_forged_far_future_frame_does_not_lock_out_the_genuine_stream():
    ep, _ = vehicle(key_text=KEY.hex())
    g = gcs(KEY)
    assert types(ep.parse(pack(g, arm()))) == ["COMMAND_LONG"]
    forged = bytearray(pack(gcs(KEY, ts=2**47), arm()))
    forged[-1] ^= 0xFF  # a bad signature with a huge timestamp (or a bit error in one)
    assert ep.parse(bytes(forged)) == []
    assert types(ep.parse(pack(g, arm()))) == ["COMMAND_LONG"]


def test_setup_signing_only_on_a_trusted_link_and_all_zero_disables(tmp_path):
    ep, sg = vehicle(tmp_path)
    ok, text = sg.setup_message(ep, m.MAVLink_setup_signing_message(1, 1, list(KEY), 123))
    assert not ok and "not a trusted link" in text and not sg.active
    tep, tsg = vehicle(tmp_path, trusted=True)
    ok, text = tsg.setup_message(tep, m.MAVLink_setup_signing_message(1, 1, list(KEY), NOW + 10 * MINUTE))
    assert ok and fingerprint(KEY) in text and tsg.active
    assert tep.mav.signing.timestamp >= NOW + 10 * MINUTE  # never below what the ground station asked for
    # Unsigned SETUP_SIGNING is let through on a trusted link (a lost key replaced over the cable) ...
    got = tep.parse(pack(gcs(), m.MAVLink_setup_signing_message(1, 1, list(OTHER), NOW)))
    assert types(got) == ["SETUP_SIGNING"]
    # ... but nothing else unsigned.
    assert tep.parse(pack(gcs(), arm())) == []
    ok, text = tsg.setup_message(tep, m.MAVLink_setup_signing_message(1, 1, [0] * 32, 0))
    assert ok and "disabled" in text and not tsg.active
    assert types(tep.parse(pack(gcs(), arm()))) == ["COMMAND_LONG"]


def test_key_and_timestamp_persist_atomically_and_a_restart_keeps_them(tmp_path):
    ep, sg = vehicle(tmp_path, trusted=True)
    sg.setup_message(ep, m.MAVLink_setup_signing_message(1, 1, list(KEY), NOW))
    path = tmp_path / "v.signing.json"
    doc = json.loads(path.read_text())
    assert doc["key"] == KEY.hex() and doc["timestamp"] >= NOW
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    assert [p.name for p in tmp_path.iterdir()] == ["v.signing.json"]  # no temporary file left behind
    future = NOW + 60 * MINUTE  # a ground station whose clock is an hour ahead
    g = gcs(KEY, ts=future)
    assert types(ep.parse(pack(g, arm()))) == ["COMMAND_LONG"]
    sg.tick(1e9)  # the wall-clock duty saves the newest timestamp
    assert json.loads(path.read_text())["timestamp"] >= future
    # "Restart": a new vehicle from the same file.
    ep2, sg2 = vehicle(tmp_path)
    assert sg2.active and ep2.mav.signing.timestamp >= future
    assert ep2.parse(pack(gcs(), arm())) == []
    assert types(ep2.parse(pack(gcs(KEY, ts=future + 100), arm()))) == ["COMMAND_LONG"]
    # A frame from more than a minute before the persisted timestamp is refused as a new stream: a frame
    # recorded before the restart cannot be replayed after it.
    stale = pack(gcs(KEY, ts=future - 2 * MINUTE), arm())
    assert ep2.parse(stale) == []


def test_rejections_are_reported_at_most_every_few_seconds():
    ep, sg = vehicle(key_text="a passphrase")
    for _ in range(3):
        ep.parse(pack(gcs(), arm()))
    texts = sg.tick(100.0)
    assert len(texts) == 1 and "3 unsigned or badly signed frames rejected" in texts[0]
    ep.parse(pack(gcs(), arm()))
    assert sg.tick(101.0) == [] and len(sg.tick(106.0)) == 1


def test_a_link_with_signing_off_neither_signs_nor_checks():
    ep = Endpoint("api", Sink(), 1)
    sg = VehicleSigning(None, KEY.hex())
    sg.attach(ep, 0, trusted=False, required=False)
    assert types(ep.parse(pack(gcs(), arm()))) == ["COMMAND_LONG"]
    assert not sg.signed_here(ep)


def test_a_corrupt_signing_file_is_a_clear_error(tmp_path):
    from fcuemu.fcu.mavlink.signing import SigningError

    p = tmp_path / "bad.json"
    p.write_text("{not json")
    with pytest.raises(SigningError, match="bad.json"):
        VehicleSigning(str(p))
