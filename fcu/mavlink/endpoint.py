"""A MAVLink endpoint: one transport plus one pymavlink codec (sequence numbers, parser, signing).

Malformed input never raises: bad frames (CRC, truncated, unknown id) are
counted in `stats.rx_bad` and dropped, the rest of the buffer is still parsed.
"""

from __future__ import annotations

from dataclasses import dataclass

from .dialect import mavlink
from .transport import open_transport


@dataclass(slots=True)
class LinkStats:
    rx_msgs: int = 0
    rx_bad: int = 0
    rx_bytes: int = 0
    tx_msgs: int = 0
    tx_bytes: int = 0


class Endpoint:
    """One MAVLink link of the firmware (API, GCS, HIL, or an extra `--mavlink URL`)."""

    def __init__(self, name: str, transport, sysid: int, compid: int = 1, tlog=None):
        self.name = name
        self.transport = transport
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.stats = LinkStats()
        self.tlog = tlog  # callable(bytes) that records every frame, or None

    @classmethod
    def open(cls, name: str, url: str, sysid: int, compid: int = 1, tlog=None) -> "Endpoint":
        return cls(name, open_transport(url), sysid, compid, tlog)

    @property
    def port(self):
        return getattr(self.transport, "port", None)

    def fileno(self) -> int:
        return self.transport.fileno()

    def poll(self) -> list:
        """Every complete, valid message available now."""
        data = self.transport.recv()
        if not data:
            return []
        self.stats.rx_bytes += len(data)
        try:
            msgs = self.mav.parse_buffer(data) or []
        except mavlink.MAVError:
            # robust_parsing makes pymavlink return bad-data messages instead of raising;
            # anything that still escapes is one more bad frame, never a crash.
            self.stats.rx_bad += 1
            return []
        good = []
        for m in msgs:
            if m.get_type() == "BAD_DATA":
                self.stats.rx_bad += 1
                continue
            good.append(m)
            if self.tlog is not None:
                self.tlog(m.get_msgbuf())
        self.stats.rx_msgs += len(good)
        return good

    def send(self, msg) -> None:
        buf = msg.pack(self.mav)
        self.transport.send(buf)
        self.stats.tx_msgs += 1
        self.stats.tx_bytes += len(buf)
        if self.tlog is not None:
            self.tlog(buf)

    def send_bytes(self, buf: bytes, count: int = 1) -> None:
        """Send frames already packed with this endpoint's codec (batching several into one write)."""
        self.transport.send(buf)
        self.stats.tx_msgs += count
        self.stats.tx_bytes += len(buf)

    def close(self) -> None:
        self.transport.close()
