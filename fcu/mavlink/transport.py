"""Byte transports under a MAVLink endpoint: UDP (out / in), TCP server, serial port.

A transport moves bytes only; framing is pymavlink's. Every transport is
non-blocking, exposes `fileno()` for the process's poll loop, and `recv()`
returns the bytes available now (b"" when none). URLs follow pymavlink's
mavutil: ``udpout:HOST:PORT``, ``udpin:HOST:PORT`` (port 0 = let the kernel
pick; ``port`` tells which), ``tcpin:HOST:PORT``, ``serial:DEVICE:BAUD`` or a
bare ``/dev/...:BAUD``.
"""

from __future__ import annotations

import errno
import select
import socket
import time

UDP_MAX = 65535
# A UDP peer that has not sent anything for this long stops receiving our stream.
CLIENT_TIMEOUT_S = 10.0


class TransportError(OSError):
    pass


def _split_host_port(rest: str, url: str) -> tuple[str, int]:
    host, sep, port = rest.rpartition(":")
    if not sep:
        raise TransportError(f"bad MAVLink URL {url!r}: expected HOST:PORT")
    try:
        return host or "0.0.0.0", int(port)
    except ValueError:
        raise TransportError(f"bad MAVLink URL {url!r}: port {port!r} is not a number") from None


class UdpOut:
    """Sends to a fixed remote (PX4's 14540/14550 style) and to whoever talks back."""

    kind = "udpout"

    def __init__(self, host: str, port: int, bind_host: str = "0.0.0.0", bind_port: int = 0):
        self.remote = (socket.gethostbyname(host), port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((bind_host, bind_port))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.clients: dict[tuple, float] = {}
        self.description = f"udpout:{host}:{port}"

    def fileno(self) -> int:
        return self.sock.fileno()

    def recv(self) -> bytes:
        chunks = []
        while True:
            try:
                data, addr = self.sock.recvfrom(UDP_MAX)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:  # ICMP from an earlier send to a closed port
                continue
            if addr != self.remote:
                self.clients[addr] = time.monotonic()
            chunks.append(data)
        return b"".join(chunks)

    def send(self, data: bytes) -> None:
        try:
            self.sock.sendto(data, self.remote)
        except (BlockingIOError, ConnectionRefusedError, InterruptedError):
            pass  # nobody listening (yet): UDP telemetry is fire-and-forget
        if self.clients:
            now = time.monotonic()
            for addr, seen in list(self.clients.items()):
                if now - seen > CLIENT_TIMEOUT_S:
                    del self.clients[addr]
                    continue
                try:
                    self.sock.sendto(data, addr)
                except (BlockingIOError, ConnectionRefusedError, InterruptedError):
                    pass

    def close(self) -> None:
        self.sock.close()


class UdpIn:
    """Listens on a port; sends to every client heard from recently."""

    kind = "udpin"

    def __init__(self, host: str, port: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, port))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.clients: dict[tuple, float] = {}
        self.description = f"udpin:{host}:{self.port}"

    def fileno(self) -> int:
        return self.sock.fileno()

    def recv(self) -> bytes:
        chunks = []
        now = None
        while True:
            try:
                data, addr = self.sock.recvfrom(UDP_MAX)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:
                continue
            if now is None:
                now = time.monotonic()
            self.clients[addr] = now
            chunks.append(data)
        return b"".join(chunks)

    def send(self, data: bytes) -> None:
        if not self.clients:
            return
        now = time.monotonic()
        for addr, seen in list(self.clients.items()):
            if now - seen > CLIENT_TIMEOUT_S:
                del self.clients[addr]
                continue
            try:
                self.sock.sendto(data, addr)
            except (BlockingIOError, ConnectionRefusedError, InterruptedError):
                pass

    def close(self) -> None:
        self.sock.close()


class TcpIn:
    """A TCP server: any number of clients, each gets every frame.

    `fileno()` is an epoll descriptor watching the listening socket and every client,
    so a caller that polls one descriptor per transport wakes for new clients and for
    what any client sends alike.
    """

    kind = "tcpin"

    def __init__(self, host: str, port: int):
        self.listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.listener.bind((host, port))
        self.listener.listen(8)
        self.listener.setblocking(False)
        self.port = self.listener.getsockname()[1]
        self.conns: list[socket.socket] = []
        self.description = f"tcpin:{host}:{self.port}"
        self._epoll = select.epoll() if hasattr(select, "epoll") else None
        if self._epoll is not None:
            self._epoll.register(self.listener.fileno(), select.EPOLLIN)

    def fileno(self) -> int:
        return self._epoll.fileno() if self._epoll is not None else self.listener.fileno()

    def _drop(self, conn) -> None:
        self.conns.remove(conn)
        if self._epoll is not None:
            try:
                self._epoll.unregister(conn.fileno())
            except (OSError, ValueError):
                pass
        conn.close()

    def extra_filenos(self) -> list[int]:
        return [c.fileno() for c in self.conns]

    def recv(self) -> bytes:
        while True:
            try:
                conn, _ = self.listener.accept()
            except (BlockingIOError, InterruptedError):
                break
            conn.setblocking(False)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self.conns.append(conn)
            if self._epoll is not None:
                self._epoll.register(conn.fileno(), select.EPOLLIN)
        chunks = []
        for conn in list(self.conns):
            while True:
                try:
                    data = conn.recv(UDP_MAX)
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:
                    data = b""
                if not data:
                    self._drop(conn)
                    break
                chunks.append(data)
        return b"".join(chunks)

    def send(self, data: bytes) -> None:
        for conn in list(self.conns):
            try:
                conn.sendall(data)
            except (BlockingIOError, InterruptedError):
                pass  # a slow client loses frames rather than stalling the firmware
            except OSError:
                self._drop(conn)

    def close(self) -> None:
        for conn in self.conns:
            conn.close()
        self.listener.close()
        if self._epoll is not None:
            self._epoll.close()


class Serial:
    """A serial device (real, or a pty from `fcuemu vserial`) through pyserial."""

    kind = "serial"

    def __init__(self, device: str, baud: int):
        import serial  # pyserial; imported here so UDP-only runs do not pay for it

        try:
            self.port_obj = serial.Serial(device, baudrate=baud, timeout=0, write_timeout=0)
        except (serial.SerialException, OSError) as e:
            raise TransportError(f"cannot open serial port {device}: {e}") from None
        self.device = device
        self.baud = baud
        self.port = None
        self.description = f"serial:{device}:{baud}"
        self._fd = self.port_obj.fileno()

    def fileno(self) -> int:
        return self._fd

    def recv(self) -> bytes:
        import os

        chunks = []
        while True:
            try:
                data = os.read(self._fd, 4096)
            except BlockingIOError:
                break
            except OSError as e:
                if e.errno in (errno.EAGAIN, errno.EINTR):
                    break
                if e.errno == errno.EIO:  # pty peer closed
                    break
                raise
            if not data:
                break
            chunks.append(data)
        return b"".join(chunks)

    def send(self, data: bytes) -> None:
        import os

        view = memoryview(data)
        while view:
            try:
                n = os.write(self._fd, view)
            except BlockingIOError:
                # A serial line is a byte stream: wait for room rather than tear a frame.
                select.select([], [self._fd], [], 0.05)
                continue
            except OSError as e:
                if e.errno == errno.EIO:
                    return
                raise
            view = view[n:]

    def close(self) -> None:
        self.port_obj.close()


def open_transport(url: str):
    """Open a transport from a pymavlink-style URL."""
    scheme, sep, rest = url.partition(":")
    if url.startswith("/dev/") or scheme == "serial":
        body = rest if scheme == "serial" else url
        device, sep, baud = body.rpartition(":")
        if not sep or not baud.isdigit():
            device, baud = body, "921600"
        return Serial(device, int(baud))
    if not sep:
        raise TransportError(f"bad MAVLink URL {url!r}")
    if scheme == "udpout" or scheme == "udp":
        host, port = _split_host_port(rest, url)
        return UdpOut(host if host != "0.0.0.0" else "127.0.0.1", port)
    if scheme == "udpin":
        host, port = _split_host_port(rest, url)
        return UdpIn(host, port)
    if scheme == "tcpin":
        host, port = _split_host_port(rest, url)
        return TcpIn(host, port)
    raise TransportError(f"unsupported MAVLink URL scheme {scheme!r} in {url!r} "
                         "(use udpout:, udpin:, tcpin:, serial:DEVICE:BAUD)")
