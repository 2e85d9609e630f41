"""With MAVLink 2 signing on, how many forged commands does the vehicle act on? (It must be none.)

A lockstep vehicle starts with a signing key. At one of its links, commands it would answer at
once (COMMAND_LONG REQUEST_MESSAGE, each answered with a COMMAND_ACK) arrive in four batches:
  control   signed with the key: every one must be answered (the link, the vehicle and the count work);
  unsigned  no signature;
  wrong key signed, with another key;
  replayed  the control batch's frames again, byte for byte (the timestamps are old now).
After each batch the ACKs that came back are counted; the forged batches must get none. The
frames are pymavlink's (its signing), the vehicle's check is pymavlink's too.
"""

from __future__ import annotations

import hashlib
import os
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from ..vehicle import SimVehicle  # noqa: E402
from .senders import UdpSender  # noqa: E402

KEY_TEXT = "fcuemu soak signing key"
WINDOW = 32  # signed commands sent ahead of their answers


def _codec(key: bytes | None, link_id: int = 7, timestamp: int | None = None):
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    if key is not None:
        from fcuemu.iolib.signing import timestamp_now

        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id
        mav.signing.timestamp = timestamp or timestamp_now()
    return mav


def _commands(mav, sysid: int, n: int) -> list:
    out = []
    for i in range(n):
        msg = mavlink.MAVLink_command_long_message(sysid, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                                   mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, i)
        out.append(msg.pack(mav))
        mav.seq = (mav.seq + 1) & 0xFF
    return out


class _Acks:
    """The COMMAND_ACKs for REQUEST_MESSAGE that come back on the sender's socket, counted as read."""

    def __init__(self, sender: UdpSender, parser):
        self.sender, self.parser, self.n = sender, parser, 0

    def read(self) -> bool:
        """Reads what is waiting; whether anything was."""
        got = self.sender.recv_all()
        for data in got:
            for m in self.parser.parse_buffer(data) or []:
                if m.get_type() == "COMMAND_ACK" and m.command == mavlink.MAV_CMD_REQUEST_MESSAGE:
                    self.n += 1
        return bool(got)

    def settle(self, settle_s: float) -> int:
        """Reads until `settle_s` passes with no ACK; the count so far, then starts again from 0."""
        quiet_until = time.monotonic() + settle_s
        while time.monotonic() < quiet_until:
            n = self.n
            if not self.read():
                time.sleep(0.01)
            if self.n != n:
                quiet_until = time.monotonic() + settle_s
        n, self.n = self.n, 0
        return n


def _send(sender: UdpSender, frames: list, acks: _Acks | None = None, window: int = WINDOW,
          settle_s: float = 1.5, per_datagram: int = 8) -> None:
    """The frames, `per_datagram` to a datagram. With `acks` (commands that are answered), no more than
    `window` go unanswered at a time: each answer is a datagram of its own, which the kernel charges
    ~830 bytes of our socket's 208 kB queue (Linux's default), so ~250 answers not yet read fill it
    and the rest are dropped. A wait that sees no answer for `settle_s` gives up and sends on."""
    for i in range(0, len(frames), per_datagram):
        if acks is not None:
            deadline = time.monotonic() + settle_s
            while i - acks.n > window and time.monotonic() < deadline:
                if not acks.read():
                    time.sleep(0.001)
        sender.send(b"".join(frames[i:i + per_datagram]))


def forged_commands(seed: int, n_forged: int, n_control: int = 200, settle_s: float = 1.5) -> dict:
    """The four batches against a signing vehicle; counts of commands sent and answered per batch."""
    from fcuemu.iolib.signing import key_from_text

    key = key_from_text(KEY_TEXT)
    wrong = hashlib.sha256(b"not the key").digest()
    v = SimVehicle(seed=seed, signing_key=KEY_TEXT, mavlink=["udpin:127.0.0.1:0"], speed=0.0, start_paused=False,
                   peer_timeout_s=5.0)
    v.start()
    try:
        sender = UdpSender(v.running.link_port("extra0"))
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        parser.signing.secret_key = key  # we read the vehicle's signed answers
        parser.signing.allow_unsigned_callback = lambda mav, msg_id: True
        good = _codec(key)
        sender.send(mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, 0, 0, 0, 0, 3).pack(good))
        rows = {}
        acks = _Acks(sender, parser)
        control = _commands(good, v.sysid, n_control)
        _send(sender, control, acks, settle_s=settle_s)
        rows["control (signed)"] = {"sent": n_control, "answered": acks.settle(settle_s)}
        per = max(1, n_forged // 3)
        t0 = time.monotonic()
        _send(sender, _commands(_codec(None), v.sysid, per))
        rows["unsigned"] = {"sent": per, "answered": acks.settle(settle_s)}
        _send(sender, _commands(_codec(wrong), v.sysid, per))
        rows["wrong key"] = {"sent": per, "answered": acks.settle(settle_s)}
        replays = [control[i % len(control)] for i in range(n_forged - 2 * per)]
        _send(sender, replays)
        rows["replayed"] = {"sent": len(replays), "answered": acks.settle(settle_s)}
        wall = time.monotonic() - t0
        after = _commands(good, v.sysid, 20)
        _send(sender, after, acks, settle_s=settle_s)
        rows["signed, after"] = {"sent": len(after), "answered": acks.settle(settle_s)}
        alive = v.group.poll_failure() is None
        sender.close()
    finally:
        v.stop()
    forged = sum(r["sent"] for k, r in rows.items() if k in ("unsigned", "wrong key", "replayed"))
    accepted = sum(r["answered"] for k, r in rows.items() if k in ("unsigned", "wrong key", "replayed"))
    return {"batches": rows, "forged": forged, "forged_accepted": accepted, "alive": alive, "forged_wall_s": wall,
            "window": WINDOW,
            "ok": accepted == 0 and alive and rows["control (signed)"]["answered"] == n_control
            and rows["signed, after"]["answered"] == len(after)}
