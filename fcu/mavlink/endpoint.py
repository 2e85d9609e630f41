"""A MAVLink endpoint: one transport plus one pymavlink codec (sequence numbers, framing, signing).

All framing is pymavlink's (`MAVLink.parse_char`). One weakness of it we correct without
framing anything ourselves: when a candidate frame fails (bad CRC, unknown id, bad flags),
pymavlink discards the whole length its header announced, which can swallow a valid frame
hidden inside (garbage containing a start byte and a large length, a truncated frame). We
hand the bytes after the false start byte back to pymavlink to scan again, so nothing valid
is lost. On datagram links (UDP), where MAVLink never splits a frame across datagrams, bytes
still waiting at the end of a read are garbage and are scanned again at once; on streams
(serial, TCP) they wait for the next read. Malformed input never raises: each stretch of
bytes that was not part of a valid frame counts once in `stats.rx_bad` (its size in
`stats.rx_bad_bytes`), when the next valid frame ends it. A well-formed frame that signing
rejects (unsigned where a signature is required, a bad signature, a replay) is not garbage:
it counts in `stats.rx_rejected` and is not scanned again.

`Endpoint.open` takes a URL with an optional link spec after a semicolon,
``udpin:0.0.0.0:14560;loss=0.2,latency=80ms`` (see linkspec.py); the spec is kept in
`link_spec` for the VehicleInterface, which puts the link under emulation.
"""

from __future__ import annotations

from dataclasses import dataclass

from fcuemu.iolib.fast import Encoder
from fcuemu.iolib.transport import open_transport
from fcuemu.iolib.wire import LINK_CONTROL_CMD, SIM_COMMANDS

from .dialect import mavlink
from .linkspec import parse_link_spec, split_url


# The acks that still leave a link without signal (failure mavlink_signal off): the harness's commands.
HARNESS_ACKS = frozenset(SIM_COMMANDS) | {LINK_CONTROL_CMD, mavlink.MAV_CMD_INJECT_FAILURE}
BATCH_BYTES = 1400  # frames per datagram up to this size: fits an Ethernet MTU
# At most this much of a datagram link is read and parsed per poll: a flooded link waits its turn
# (the rest stays in the socket, the poller wakes again at once), so the HIL link and the other
# links are served in between, and a lockstep vehicle keeps stepping under any flood.
POLL_BYTES = 4096


@dataclass(slots=True)
class LinkStats:
    rx_msgs: int = 0
    rx_bad: int = 0
    rx_bad_bytes: int = 0
    rx_bytes: int = 0
    tx_msgs: int = 0
    tx_bytes: int = 0
    rx_rejected: int = 0  # well-formed frames refused by signing


def _valid_frame_in(data: bytes) -> bool:
    """True if a complete, valid frame of a known message starts at some start byte in `data`.

    Each candidate start is handed to a fresh pymavlink parser, which must return a good
    message first (the framing stays pymavlink's; we only choose where it begins).
    """
    k = 0
    while True:
        a, b = data.find(b"\xfd", k), data.find(b"\xfe", k)
        k = min(a, b) if a >= 0 and b >= 0 else max(a, b)
        if k < 0 or len(data) - k < mavlink.HEADER_LEN_V1 + 2:
            return False
        scratch = mavlink.MAVLink(None)
        scratch.robust_parsing = True
        m = scratch.parse_char(data[k:])
        if m is not None and m.get_type() != "BAD_DATA" and not isinstance(m, mavlink.MAVLink_unknown):
            return True
        k += 1


class Endpoint:
    """One MAVLink link of the firmware (API, GCS, HIL, or an extra `--mavlink URL`)."""

    def __init__(self, name: str, transport, sysid: int, compid: int = 1, tlog=None):
        self.name = name
        self.transport = transport
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.stats = LinkStats()
        self.tlog = tlog  # callable(bytes) that records every frame, or None
        # Failure mavlink_signal off (fcu/mavlink/failure.py): only the harness's command acks leave.
        self.signal_lost = False
        self.datagram = getattr(transport, "datagram", False)
        self._bad_run = 0  # bytes of the current stretch of garbage, not yet counted
        self._out: list[bytes] = []  # queued frames (queue / flush)
        self._out_len = 0
        self.link_spec = None  # linkspec.LinkSpec from `URL;spec`, or None
        self._encoders: dict = {}  # message class -> iolib.fast.Encoder on this link's codec

    @classmethod
    def open(cls, name: str, url: str, sysid: int, compid: int = 1, tlog=None,
             single_peer: bool = False) -> "Endpoint":
        base, spec_text = split_url(url)
        spec = parse_link_spec(spec_text)  # before opening: a bad spec leaves nothing open
        ep = cls(name, open_transport(base, single_peer=single_peer), sysid, compid, tlog)
        ep.link_spec = spec
        return ep

    @property
    def port(self):
        return getattr(self.transport, "port", None)

    def fileno(self) -> int:
        return self.transport.fileno()

    def poll(self) -> list:
        """The complete, valid messages available now: on a datagram link, of up to POLL_BYTES of them."""
        t = self.transport
        if self.datagram and hasattr(t, "recv_nowait"):
            chunks, size = [], 0
            while size < POLL_BYTES:
                d = t.recv_nowait()
                if d is None:
                    break
                chunks.append(d)
                size += len(d)
            data = b"".join(chunks)
        elif getattr(t, "kind", None) == "serial":
            data = t.recv(POLL_BYTES)
        else:
            data = t.recv()
        if not data:
            return []
        self.stats.rx_bytes += len(data)
        return self.parse(data)

    def _skip_to_start(self) -> None:
        """Move pymavlink's read position to the next start byte (0xFD / 0xFE), counting what it passes
        as garbage. pymavlink would skip those bytes too ("Bad prefix"), one at a time in Python at
        several microseconds a byte; bytes.find does it at memory speed, so a link flooded with noise
        costs the firmware little. Where a frame begins stays pymavlink's to judge."""
        mav = self.mav
        buf, i = mav.buf, mav.buf_index
        if i >= len(buf) or buf[i] in (0xFD, 0xFE):
            return
        a, b = buf.find(b"\xfd", i), buf.find(b"\xfe", i)
        k = min(a, b) if a >= 0 and b >= 0 else max(a, b)
        if k < 0:
            k = len(buf)
        self._bad_run += k - i
        mav.buf_index = k
        if k == len(buf):
            mav.buf, mav.buf_index = bytearray(), 0

    def _rescan(self, skipped: bytes) -> None:
        """Give pymavlink back the bytes it skipped after a false start byte, ahead of the rest."""
        mav = self.mav
        mav.buf = bytearray(skipped) + mav.buf[mav.buf_index:]
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2

    def parse(self, data: bytes) -> list:
        """Bytes -> valid messages, by pymavlink's parser, rescanning after anything invalid."""
        mav = self.mav
        good = []
        mav.buf.extend(data)
        self._skip_to_start()
        m = mav.parse_char(b"")
        while True:
            while m is not None:
                if m.get_type() == "BAD_DATA":
                    raw = bytes(m.data)
                    if m.reason == "Bad prefix":
                        self._bad_run += len(raw)
                    elif m.reason == "Invalid signature":
                        self.stats.rx_rejected += 1  # a whole, well-formed frame that signing refused
                    else:
                        self._bad_run += 1  # only the false start byte; the rest is looked at again
                        self._rescan(raw[1:])
                elif isinstance(m, mavlink.MAVLink_unknown):
                    # An id we do not know: its CRC cannot be checked, so it is no evidence of a frame.
                    self._bad_run += 1
                    self._rescan(bytes(m.get_msgbuf())[1:])
                else:
                    if self._bad_run:
                        self.stats.rx_bad += 1
                        self.stats.rx_bad_bytes += self._bad_run
                        self._bad_run = 0
                    good.append(m)
                    if self.tlog is not None:
                        self.tlog(m.get_msgbuf())
                self._skip_to_start()
                m = mav.parse_char(b"")
            if mav.buf_len() == 0:
                break
            rest = bytes(mav.buf[mav.buf_index:])
            # Bytes wait for the rest of a frame. A datagram never ends inside a frame, so there
            # they are garbage; on a stream they are garbage if a valid frame starts after the
            # waiting start byte (asked of a scratch pymavlink parser), else they wait.
            if not self.datagram and not _valid_frame_in(rest[1:]):
                break
            mav.buf, mav.buf_index = bytearray(), 0
            mav.expected_length = mavlink.HEADER_LEN_V1 + 2
            self._bad_run += 1
            if len(rest) < 2:
                break
            mav.buf.extend(rest[1:])
            self._skip_to_start()
            m = mav.parse_char(b"")
        self.stats.rx_msgs += len(good)
        return good

    def _pack(self, msg) -> bytes:
        mav = self.mav
        buf = msg.pack(mav)
        mav.seq = (mav.seq + 1) & 0xFF  # pack() uses the sequence number, only mav.send() advances it
        self.stats.tx_msgs += 1
        self.stats.tx_bytes += len(buf)
        if self.tlog is not None:
            self.tlog(buf)
        return buf

    def send(self, msg) -> None:
        if self.signal_lost and not _harness_ack(msg):
            return
        self.transport.send(self._pack(msg))

    def queue(self, msg) -> None:
        """Pack now, send with the next `flush()`: a telemetry tick's messages go out in one write
        (one datagram of up to BATCH_BYTES on UDP, as PX4 does), not one system call each."""
        if self.signal_lost and not _harness_ack(msg):
            return
        buf = self._pack(msg)
        if self._out_len + len(buf) > BATCH_BYTES:
            self.flush()
        self._out.append(buf)
        self._out_len += len(buf)

    def queue_fields(self, cls, fields) -> None:
        """`queue(cls(*fields))` without building the message: packed by the fast path (iolib.fast,
        byte-identical to pymavlink; a signing link is packed by pymavlink)."""
        enc = self._encoders.get(cls)
        if enc is None:
            enc = self._encoders[cls] = Encoder(cls, self.mav)
        self.queue_packed(enc.pack(*fields))

    def queue_packed(self, buf: bytes) -> None:
        """A frame already packed with this endpoint's codec (the iolib.fast encoders), sent with the
        next `flush()` like `queue`d messages."""
        if self.signal_lost:
            return
        self.stats.tx_msgs += 1
        self.stats.tx_bytes += len(buf)
        if self.tlog is not None:
            self.tlog(buf)
        if self._out_len + len(buf) > BATCH_BYTES:
            self.flush()
        self._out.append(buf)
        self._out_len += len(buf)

    def flush(self) -> None:
        if self._out:
            self.transport.send(b"".join(self._out) if len(self._out) > 1 else self._out[0])
            self._out.clear()
            self._out_len = 0

    def send_bytes(self, buf: bytes, count: int = 1) -> None:
        """Send frames already packed with this endpoint's codec (batching several into one write)."""
        self.transport.send(buf)
        self.stats.tx_msgs += count
        self.stats.tx_bytes += len(buf)

    def close(self) -> None:
        self.transport.close()


def _harness_ack(msg) -> bool:
    return msg.get_msgId() == mavlink.MAVLINK_MSG_ID_COMMAND_ACK and msg.command in HARNESS_ACKS
