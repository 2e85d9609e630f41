"""Signing on the link: a Link against a signing peer (signs, verifies, rejects replays and strangers, probes)."""

import socket

from pymavlink.dialects.v20 import common as m

from fcuemu.groundstation.commands import dashboard
from fcuemu.groundstation.link.connection import Link
from fcuemu.iolib.signing import timestamp_now

KEY = bytes(range(32))


class SigningPeer:
    """A vehicle stand-in on a UDP socket whose frames are signed (pymavlink) with `key`."""

    def __init__(self, key):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.mav = m.MAVLink(None, srcSystem=7, srcComponent=1)
        self.mav.signing.secret_key = key
        self.mav.signing.sign_outgoing = True
        self.mav.signing.timestamp = timestamp_now()

    def frame(self, msg):
        buf = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        return buf

    def heartbeat(self):
        return self.frame(m.MAVLink_heartbeat_message(2, 12, 0, 0, 4, 3))

    def send_to(self, addr, buf):
        self.sock.sendto(buf, addr)

    def close(self):
        self.sock.close()


def _link_and_peer(key_link, key_peer):
    peer = SigningPeer(key_peer)
    link = Link(f"udpout:127.0.0.1:{peer.port}", signing_key=key_link)
    peer.sock.settimeout(5)
    data, addr = peer.sock.recvfrom(65535)  # the link's first heartbeat tells us where it is
    frame = m.MAVLink(None).parse_char(data)
    return link, peer, addr, frame


def test_a_link_with_the_key_signs_verifies_and_rejects_replays_and_strangers():
    link, peer, addr, first = _link_and_peer(KEY, KEY)
    try:
        assert first._header.incompat_flags & m.MAVLINK_IFLAG_SIGNED  # what we send is signed
        hb = peer.heartbeat()
        peer.send_to(addr, hb)
        assert link.wait_for(lambda: 7 in link.vehicles, 5.0, check_alive=False)
        link.target = 7
        for _ in range(3):
            peer.send_to(addr, peer.heartbeat())
        assert link.wait_for(lambda: link.signed_from_vehicle >= 3, 5.0, check_alive=False)
        peer.send_to(addr, hb)  # a replay
        stranger = SigningPeer(bytes(32))
        stranger.mav.srcSystem = 7
        peer.send_to(addr, stranger.heartbeat())  # signed with another key
        plain = m.MAVLink(None, srcSystem=51, srcComponent=68)
        peer.send_to(addr, m.MAVLink_radio_status_message(150, 140, 88, 40, 42, 3, 1).pack(plain))
        assert link.wait_for(lambda: link.radio is not None and link.mav.signing.reject_count >= 2, 5.0,
                             check_alive=False)
        snap = link.link_snapshot()
        sg = snap["signing"]
        assert sg["enabled"] and sg["rejected"] == 2 and sg["unsigned"] >= 1 and sg["signed_from_vehicle"] == 3
        assert snap["radio"]["txbuf_pct"] == 88 and snap["radio"]["sysid"] == 51
        lines = "\n".join(dashboard.link_lines({**snap, "received": 1, "lost": 0, "loss_pct": 0.0}))
        assert "signing        on, key" in lines and "2 rejected" in lines and "txbuf 88% free" in lines
        stranger.close()
    finally:
        link.close()
        peer.close()


def test_a_probe_recognises_frames_signed_with_a_new_key_before_switching():
    new = bytes(31) + b"\x01"
    link, peer, addr, _ = _link_and_peer(None, new)
    try:
        link.start_probe(new)
        peer.send_to(addr, peer.heartbeat())
        assert link.wait_for(lambda: link.probe_ok, 5.0, check_alive=False)
        assert link.signing_key is None  # the probe does not change what we sign with
    finally:
        link.close()
        peer.close()
