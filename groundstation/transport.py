"""Byte transports for the link, from pymavlink-style URLs.

The common ones (udpin, udpout, tcp, tcpin, serial) are small sockets / pyserial here,
so `gcs` starts fast (pymavlink.mavutil pulls in numpy); anything else pymavlink's
mavutil understands (udpbcast:, mcast:, ws:, uds: ...) goes through mavutil as a byte
pipe. Every transport is non-blocking and has `fileno()` for select(), `recv()` (the
bytes available now, b"" if none), `write(bytes)` and `close()`.

URLs: ``udpin:HOST:PORT`` (listen; answer whoever talks), ``udpout:HOST:PORT`` (send
there), ``udp:HOST:PORT`` (= udpin, as in mavutil), ``tcp:HOST:PORT`` (connect),
``tcpin:HOST:PORT`` (listen for one client), a serial device ``/dev/ttyUSB0[:BAUD]``,
``serial:/dev/ttyACM0:115200`` or ``COM3:57600``. MAVSDK-style ``udp://:14540``,
``udpin://``, ``tcp://HOST:PORT`` and ``serial:///dev/ttyUSB0:57600`` are accepted too.
"""

from __future__ import annotations

import errno
import os
import socket
import time

UDP_MAX = 65535
PEER_TIMEOUT_S = 10.0
DEFAULT_BAUD = 57600


class TransportError(OSError):
    pass


def parse_url(url: str, baud: int | None = None) -> tuple[str, str, object]:
    """(kind, address, extra): kind in udpin, udpout, tcp, tcpin, serial, mavutil."""
    u = url.strip()
    if "://" in u:
        scheme, rest = u.split("://", 1)
        if scheme == "udp":  # MAVSDK: udp://[host]:port listens
            host, _, port = rest.rpartition(":")
            u = f"udpin:{host or '0.0.0.0'}:{port}"
        elif scheme == "serial":
            u = "serial:" + rest
        else:
            u = f"{scheme}:{rest}"
    if u.startswith("serial:") or u.startswith("/dev/") or u.upper().startswith("COM"):
        body = u[len("serial:"):] if u.startswith("serial:") else u
        for sep in (":", ","):
            dev, s, b = body.rpartition(sep)
            if s and b.isdigit() and dev:
                return "serial", dev, int(b)
        return "serial", body, baud or DEFAULT_BAUD
    scheme, sep, rest = u.partition(":")
    if scheme in ("udpin", "udpout", "udp", "tcp", "tcpin"):
        host, s, port = rest.rpartition(":")
        if not s or not port.isdigit():
            raise TransportError(f"bad connection {url!r}: expected {scheme}:HOST:PORT")
        kind = "udpin" if scheme == "udp" else scheme
        return kind, host or ("0.0.0.0" if kind in ("udpin", "tcpin") else "127.0.0.1"), int(port)
    if sep and scheme in ("udpbcast", "mcast", "ws", "wss", "wsserver", "uds", "unix"):
        return "mavutil", u, baud
    raise TransportError(f"unsupported connection {url!r}: use udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, "
                         "tcpin:HOST:PORT or a serial device DEVICE[:BAUD]")


def open_transport(url: str, baud: int | None = None, connect_timeout: float = 5.0):
    kind, addr, extra = parse_url(url, baud)
    try:
        if kind == "udpin":
            return UdpIn(addr, extra)
        if kind == "udpout":
            return UdpOut(addr, extra)
        if kind == "tcp":
            return TcpClient(addr, extra, connect_timeout)
        if kind == "tcpin":
            return TcpServer(addr, extra)
        if kind == "serial":
            return SerialPort(addr, extra)
        return MavutilPipe(addr, extra)
    except TransportError:
        raise
    except OSError as e:
        raise TransportError(f"cannot open {url}: {e.strerror or e}") from None


class UdpIn:
    """Listens; sends to every peer heard from in the last PEER_TIMEOUT_S."""

    def __init__(self, host: str, port: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind((host, port))
        self.sock.setblocking(False)
        self.peers: dict = {}

    def fileno(self) -> int:
        return self.sock.fileno()

    def recv(self) -> bytes:
        chunks = []
        while True:
            try:
                data, addr = self.sock.recvfrom(UDP_MAX)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:
                continue
            self.peers[addr] = time.monotonic()
            chunks.append(data)
        return b"".join(chunks)

    def write(self, data: bytes) -> None:
        now = time.monotonic()
        for addr, seen in list(self.peers.items()):
            if now - seen > PEER_TIMEOUT_S and len(self.peers) > 1:
                del self.peers[addr]
                continue
            try:
                self.sock.sendto(data, addr)
            except (BlockingIOError, ConnectionRefusedError, InterruptedError):
                pass

    def close(self) -> None:
        self.sock.close()


class UdpOut:
    """Sends to a fixed address; receives from anyone (the vehicle answers from its port)."""

    def __init__(self, host: str, port: int):
        self.remote = (socket.gethostbyname(host), port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("0.0.0.0", 0))
        self.sock.setblocking(False)

    def fileno(self) -> int:
        return self.sock.fileno()

    def recv(self) -> bytes:
        chunks = []
        while True:
            try:
                data, _ = self.sock.recvfrom(UDP_MAX)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:  # ICMP: nobody listens there (yet)
                continue
            chunks.append(data)
        return b"".join(chunks)

    def write(self, data: bytes) -> None:
        try:
            self.sock.sendto(data, self.remote)
        except (BlockingIOError, ConnectionRefusedError, InterruptedError):
            pass

    def close(self) -> None:
        self.sock.close()


class _Stream:
    """A connected TCP socket."""

    conn: socket.socket | None = None
    closed_by_peer = False

    def recv(self) -> bytes:
        if self.conn is None:
            return b""
        chunks = []
        while True:
            try:
                data = self.conn.recv(UDP_MAX)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as e:
                raise TransportError(f"connection lost: {e.strerror or e}") from None
            if not data:
                self.closed_by_peer = True
                raise TransportError("connection closed by the peer")
            chunks.append(data)
        return b"".join(chunks)

    def write(self, data: bytes) -> None:
        if self.conn is None:
            return
        try:
            self.conn.sendall(data)
        except (BlockingIOError, InterruptedError):
            pass
        except OSError as e:
            raise TransportError(f"connection lost: {e.strerror or e}") from None


class TcpClient(_Stream):
    def __init__(self, host: str, port: int, timeout: float):
        deadline = time.monotonic() + timeout
        last = None
        while True:
            try:
                self.conn = socket.create_connection((host, port), timeout=max(0.1, deadline - time.monotonic()))
                break
            except OSError as e:
                last = e
                if time.monotonic() + 0.2 >= deadline:
                    raise TransportError(f"cannot connect to tcp:{host}:{port}: {last.strerror or last}") from None
                time.sleep(0.2)
        self.conn.setblocking(False)
        self.conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def fileno(self) -> int:
        return self.conn.fileno()

    def close(self) -> None:
        self.conn.close()


class TcpServer(_Stream):
    """Listens and serves the first client that connects."""

    def __init__(self, host: str, port: int):
        self.listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.listener.bind((host, port))
        self.listener.listen(1)
        self.listener.setblocking(False)

    def fileno(self) -> int:  # the listener until a client connects, then the client
        return self.conn.fileno() if self.conn is not None else self.listener.fileno()

    def recv(self) -> bytes:
        if self.conn is None:
            try:
                c, _ = self.listener.accept()
            except (BlockingIOError, InterruptedError):
                return b""
            c.setblocking(False)
            c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self.conn = c
        return super().recv()

    def close(self) -> None:
        if self.conn is not None:
            self.conn.close()
        self.listener.close()


class SerialPort:
    def __init__(self, device: str, baud: int):
        import serial  # pyserial: only serial users pay for the import

        try:
            self.port = serial.Serial(device, baudrate=baud, timeout=0, write_timeout=1.0)
        except (serial.SerialException, OSError) as e:
            raise TransportError(f"cannot open serial port {device}: {e}") from None
        self.device = device
        self._fd = self.port.fileno()

    def fileno(self) -> int:
        return self._fd

    def recv(self) -> bytes:
        chunks = []
        while True:
            try:
                data = os.read(self._fd, 4096)
            except BlockingIOError:
                break
            except OSError as e:
                if e.errno in (errno.EAGAIN, errno.EINTR):
                    break
                raise TransportError(f"serial port {self.device}: {e.strerror or e}") from None
            if not data:
                break
            chunks.append(data)
        return b"".join(chunks)

    def write(self, data: bytes) -> None:
        try:
            self.port.write(data)
        except Exception as e:  # pyserial's SerialTimeoutException / SerialException
            raise TransportError(f"serial port {self.device}: {e}") from None

    def close(self) -> None:
        self.port.close()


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

    def write(self, data: bytes) -> None:
        self.conn.write(data)

    def close(self) -> None:
        self.conn.close()
