"""The ground station's byte transports: iolib's (UDP, TCP, serial) plus mavutil for the rest.

The common URLs (udpin, udpout, udp, tcp, tcpin, serial devices, MAVSDK-style ``udp://``)
open iolib's small socket / pyserial transports, so `gcs` starts fast (pymavlink.mavutil
pulls in numpy); anything else pymavlink's mavutil understands (udpbcast:, mcast:, ws:,
uds: ...) goes through mavutil as a byte pipe. Every transport is non-blocking and has
`fileno()` for select(), `recv()` (the bytes available now, b"" if none), `send(bytes)` and
`close()`.
"""

from __future__ import annotations

import os

from fcuemu.iolib.transport import TransportError, open_transport as _open_iolib, parse_url as _parse_iolib

DEFAULT_BAUD = 57600
_MAVUTIL_SCHEMES = ("udpbcast", "mcast", "ws", "wss", "wsserver", "uds", "unix")

__all__ = ["TransportError", "open_transport", "parse_url", "MavutilPipe"]


def parse_url(url: str, baud: int | None = None) -> tuple[str, str, object]:
    """(kind, address, port or baud); kind "mavutil" for what only mavutil opens."""
    kind, addr, extra = _parse_iolib(url, baud or DEFAULT_BAUD)
    if kind != "other":
        return kind, addr, extra
    if addr.partition(":")[0] in _MAVUTIL_SCHEMES:
        return "mavutil", addr, baud
    raise TransportError(f"unsupported connection {url!r}: use udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, "
                         "tcpin:HOST:PORT or a serial device DEVICE[:BAUD]")


def open_transport(url: str, baud: int | None = None, connect_timeout: float = 5.0):
    kind, addr, _ = parse_url(url, baud)
    if kind == "mavutil":
        return MavutilPipe(addr, baud)
    return _open_iolib(url, default_baud=baud or DEFAULT_BAUD, connect_timeout_s=connect_timeout)


class MavutilPipe:
    """Anything else pymavlink's mavutil can open, used as a byte pipe."""

    def __init__(self, device: str, baud):
        os.environ["MAVLINK20"] = "1"
        from pymavlink import mavutil

        kw = {"baud": baud} if baud else {}
        try:
            self.conn = mavutil.mavlink_connection(device, **kw)
        except Exception as e:
            raise TransportError(f"cannot open {device}: {e}") from None
        self.fd = getattr(self.conn, "fd", None)
        self.description = device

    def fileno(self) -> int:
        if self.fd is None:
            raise TransportError("this connection has no file descriptor to wait on")
        return self.fd

    def recv(self) -> bytes:
        chunks = []
        for _ in range(64):
            d = self.conn.recv(4096)
            if not d:
                break
            chunks.append(d.encode("latin-1") if isinstance(d, str) else bytes(d))
        return b"".join(chunks)

    def send(self, data: bytes) -> None:
        self.conn.write(data)

    def close(self) -> None:
        self.conn.close()
