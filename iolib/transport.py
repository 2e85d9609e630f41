"""Byte transports under a MAVLink endpoint: UDP (out / in), TCP (server / client), serial.

A transport moves bytes only; framing is pymavlink's. Every transport is non-blocking,
has `fileno()` for a poll loop, `recv()` (the bytes available now, b"" when none), `send()`,
`close()`, a `description`, and `datagram` (True for UDP, where each datagram holds whole
frames; UDP transports also give `recv_datagrams()`, one bytes object per datagram).
`write` is `send`, so a transport can be pymavlink's `MAVLink(file)` for `mav.send(msg)`.

URLs follow pymavlink's mavutil: ``udpout:HOST:PORT`` (send there, and to whoever talks
back), ``udpin:HOST:PORT`` (listen; port 0 = let the kernel pick, `port` tells which; answer
everyone heard from recently), ``udp:HOST:PORT`` (= udpin, as in mavutil), ``tcpin:HOST:PORT``
(a server for any number of clients), ``tcp:HOST:PORT`` (connect), a serial device
``serial:DEVICE:BAUD`` or ``/dev/...:BAUD`` (also ``COM3:57600``). MAVSDK-style
``udp://[HOST]:PORT`` (listen), ``udpin://``, ``udpout://``, ``tcp://`` and
``serial:///dev/ttyUSB0:57600`` are accepted too.
"""

from __future__ import annotations

import errno
import os
import select
import socket
import struct
import time

UDP_MAX = 65535
# A UDP peer that has not sent anything for this long stops receiving our stream.
CLIENT_TIMEOUT_S = 10.0


class TransportError(OSError):
    pass


class _Spin:
    """`spin_readable` for any transport with a file descriptor."""

    _spin_poll = None

    def spin_readable(self, spin_s: float) -> bool:
        """Busy-wait up to `spin_s` for input, yielding the CPU each round; True once some waits.
        Lockstep's hot path: a peer that is running when the bytes come needs no wake-up, and a
        wake-up across cores is the dearest part of a cycle (BENCHMARKS.md)."""
        p = self._spin_poll
        if p is None:
            p = self._spin_poll = select.poll()
            p.register(self.fileno(), select.POLLIN)
        end = time.perf_counter() + spin_s
        while True:
            if p.poll(0):
                return True
            if time.perf_counter() >= end:
                return False
            os.sched_yield()  # a partner on this core gets to run


def parse_url(url: str, default_baud: int = 57600) -> tuple[str, str, int]:
    """(kind, host or device, port or baud): kind in udpin, udpout, tcpin, tcp, serial, other."""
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
                if int(b) <= 0:
                    raise TransportError(f"bad MAVLink URL {url!r}: the baud rate must be positive (got {b})")
                return "serial", dev, int(b)
        return "serial", body, default_baud
    scheme, sep, rest = u.partition(":")
    if scheme in ("udpin", "udpout", "udp", "tcp", "tcpin"):
        host, s, port = rest.rpartition(":")
        if not s or not port.isdigit():
            raise TransportError(f"bad MAVLink URL {url!r}: expected {scheme}:HOST:PORT")
        kind = "udpin" if scheme == "udp" else scheme
        lowest = 0 if kind in ("udpin", "tcpin") else 1  # a listener may take 0: the kernel picks
        if not lowest <= int(port) <= 65535:
            raise TransportError(f"bad MAVLink URL {url!r}: port must be in [{lowest}, 65535] (got {port})")
        default_host = "0.0.0.0" if kind in ("udpin", "tcpin") else "127.0.0.1"
        if kind in ("udpout", "tcp") and host == "0.0.0.0":
            host = "127.0.0.1"
        return kind, host or default_host, int(port)
    return "other", u, default_baud


def open_transport(url: str, default_baud: int = 57600, connect_timeout_s: float = 5.0, single_peer: bool = False):
    """Open a transport. `single_peer`: a udpin transport talks only to the last sender; a udpout
    transport is connected to its remote, so the kernel drops datagrams from anyone else (a
    point-to-point link such as HIL, where a stray sender must not pass for the peer)."""
    kind, addr, extra = parse_url(url, default_baud)
    try:
        if kind == "udpin":
            return UdpIn(addr, extra, single_peer=single_peer)
        if kind == "udpout":
            return UdpOut(addr, extra, single_peer=single_peer)
        if kind == "tcpin":
            return TcpIn(addr, extra)
        if kind == "tcp":
            return TcpClient(addr, extra, connect_timeout_s)
        if kind == "serial":
            return Serial(addr, extra)
    except TransportError:
        raise
    except OSError as e:
        raise TransportError(f"cannot open {url}: {e.strerror or e}") from None
    raise TransportError(f"unsupported MAVLink URL {url!r} (use udpin:, udpout:, tcpin:, tcp:, serial:DEVICE:BAUD)")


class _Udp(_Spin):
    datagram = True
    _rcvtimeo = None

    def write(self, data: bytes) -> None:
        self.send(data)

    def recv_nowait(self):
        """One waiting datagram, or None (no exception on the empty path's hot loop)."""
        try:
            data, addr = self.sock.recvfrom(UDP_MAX, socket.MSG_DONTWAIT)
        except (BlockingIOError, InterruptedError, ConnectionRefusedError):
            return None
        self._heard(addr)
        return data

    def recv_wait(self, timeout_s: float):
        """Wait up to `timeout_s` for one datagram in a single system call (a kernel receive
        timeout on a blocking socket, not select + recv); None on timeout. The lockstep hot path."""
        if timeout_s != self._rcvtimeo:
            if self._rcvtimeo is None:
                self.sock.setblocking(True)  # every other read here passes MSG_DONTWAIT
            sec = int(timeout_s)
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO,
                                 struct.pack("ll", sec, max(1, int((timeout_s - sec) * 1e6))))
            self._rcvtimeo = timeout_s
        try:
            data, addr = self.sock.recvfrom(UDP_MAX)
        except (BlockingIOError, InterruptedError, ConnectionRefusedError, socket.timeout):
            return None
        self._heard(addr)
        return data

    def recv_datagrams(self) -> list:
        """Every datagram waiting now."""
        chunks = []
        while True:
            data = self.recv_nowait()
            if data is None:
                return chunks
            chunks.append(data)

    def fileno(self) -> int:
        return self.sock.fileno()

    def recv(self) -> bytes:
        return b"".join(self.recv_datagrams())

    def close(self) -> None:
        self.sock.close()

    def _send_clients(self, data: bytes) -> None:
        now = time.monotonic()
        for addr, seen in list(self.clients.items()):
            if now - seen > CLIENT_TIMEOUT_S:
                del self.clients[addr]
                continue
            try:
                self.sock.sendto(data, addr)
            except (BlockingIOError, ConnectionRefusedError, InterruptedError):
                pass


class UdpOut(_Udp):
    """Sends to a fixed remote (PX4's 14540/14550 style) and to whoever talks back."""

    kind = "udpout"

    def __init__(self, host: str, port: int, bind_host: str = "0.0.0.0", bind_port: int = 0,
                 single_peer: bool = False):
        self.remote = (socket.gethostbyname(host), port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((bind_host, bind_port))
        if single_peer:
            self.sock.connect(self.remote)
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.clients: dict[tuple, float] = {}
        self.description = f"udpout:{host}:{port}"

    def _heard(self, addr) -> None:
        if addr != self.remote:
            self.clients[addr] = time.monotonic()

    def send(self, data: bytes) -> None:
        try:
            self.sock.sendto(data, self.remote)
        except (BlockingIOError, ConnectionRefusedError, InterruptedError):
            pass  # nobody listening (yet): UDP telemetry is fire-and-forget
        if self.clients:
            self._send_clients(data)


class UdpIn(_Udp):
    """Listens on a port; sends to every client heard from recently (or, single_peer, to the last one)."""

    kind = "udpin"

    def __init__(self, host: str, port: int, single_peer: bool = False):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, port))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.clients: dict[tuple, float] = {}
        self.single_peer = single_peer
        self.peer = None
        self.description = f"udpin:{host}:{self.port}"

    def _heard(self, addr) -> None:
        if self.single_peer:
            if addr != self.peer:
                self.peer = addr
                self.sock.connect(addr)  # send() on a connected socket skips the address lookup
        else:
            self.clients[addr] = time.monotonic()

    def recv_unadopted(self):
        """(datagram, sender) waiting now, or None, leaving the sender unheard: a single-peer
        transport vets a would-be peer (`adopt` it after) before it talks only to it."""
        try:
            return self.sock.recvfrom(UDP_MAX, socket.MSG_DONTWAIT)
        except (BlockingIOError, InterruptedError, ConnectionRefusedError):
            return None

    def adopt(self, addr) -> None:
        self._heard(addr)

    def send(self, data: bytes) -> None:
        if self.single_peer:
            if self.peer is not None:
                try:
                    self.sock.send(data)
                except (BlockingIOError, ConnectionRefusedError, InterruptedError):
                    pass
            return
        if self.clients:
            self._send_clients(data)


class _SocketStream:
    datagram = False

    def write(self, data: bytes) -> None:
        self.send(data)

    @staticmethod
    def _read_all(sock) -> tuple[bytes, bool]:
        """(bytes available, closed?) from a non-blocking stream socket."""
        chunks = []
        while True:
            try:
                data = sock.recv(UDP_MAX)
            except (BlockingIOError, InterruptedError):
                return b"".join(chunks), False
            except OSError:
                return b"".join(chunks), True
            if not data:
                return b"".join(chunks), True
            chunks.append(data)


class TcpIn(_SocketStream):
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
            data, closed = self._read_all(conn)
            chunks.append(data)
            if closed:
                self._drop(conn)
        return b"".join(chunks)

    def send(self, data: bytes) -> None:
        for conn in list(self.conns):
            try:
                conn.sendall(data)
            except (BlockingIOError, InterruptedError):
                pass  # a slow client loses frames rather than stalling the sender
            except OSError:
                self._drop(conn)

    def close(self) -> None:
        for conn in self.conns:
            conn.close()
        self.listener.close()
        if self._epoll is not None:
            self._epoll.close()


class TcpClient(_SocketStream):
    """Connects to a TCP server (MAVProxy's tcp:, a vehicle's tcpin:), retrying until the timeout.

    A client's link is its one connection: when the server goes away, recv()/send() raise
    TransportError ("connection closed by the peer"), so the program can say so.
    """

    kind = "tcp"

    def __init__(self, host: str, port: int, timeout_s: float = 5.0):
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                self.sock = socket.create_connection((host, port), timeout=max(0.1, deadline - time.monotonic()))
                break
            except OSError as e:
                if time.monotonic() + 0.2 >= deadline:
                    raise TransportError(f"cannot connect to tcp:{host}:{port}: {e.strerror or e}") from None
                time.sleep(0.2)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.description = f"tcp:{host}:{port}"

    def fileno(self) -> int:
        return self.sock.fileno()

    def recv(self) -> bytes:
        data, closed = self._read_all(self.sock)
        if closed and not data:
            raise TransportError("connection closed by the peer")
        return data

    def send(self, data: bytes) -> None:
        try:
            self.sock.sendall(data)
        except (BlockingIOError, InterruptedError):
            pass
        except OSError as e:
            raise TransportError(f"connection lost: {e.strerror or e}") from None

    def close(self) -> None:
        self.sock.close()


class _FdStream(_Spin):
    """A byte stream on one file descriptor `_fd` (a serial device, a pty's controlling end)."""

    datagram = False

    def write(self, data: bytes) -> None:
        self.send(data)

    def fileno(self) -> int:
        return self._fd

    def recv(self, max_bytes: int | None = None) -> bytes:
        """What the line has now (up to `max_bytes`: a reader that keeps up with a fast writer stops)."""
        chunks, size = [], 0
        while max_bytes is None or size < max_bytes:
            try:
                data = os.read(self._fd, 4096)
            except BlockingIOError:
                break
            except OSError as e:
                if e.errno in (errno.EAGAIN, errno.EINTR, errno.EIO):  # EIO: the pty's other end is closed
                    break
                raise
            if not data:
                break
            chunks.append(data)
            size += len(data)
        return b"".join(chunks)

    def send(self, data: bytes) -> None:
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


class Serial(_FdStream):
    """A serial device (real, or a pty from `fcuemu vserial` or the simulator) through pyserial."""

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

    def close(self) -> None:
        self.port_obj.close()


def open_raw_pty() -> tuple[int, int, str]:
    """A pseudo-terminal as one end of a serial line: (controlling end, non-blocking; terminal end,
    raw; the terminal end's device path, /dev/pts/N, which a program opens as a serial port)."""
    import tty

    master, slave = os.openpty()
    tty.setraw(slave)  # no echo, no CR/LF translation: the line is 8-bit clean
    os.set_blocking(master, False)
    return master, slave, os.ttyname(slave)


class PtyDevice(_FdStream):
    """The device side of a serial line the simulator offers: a pseudo-terminal whose terminal end
    (`device`, /dev/pts/N) the firmware opens as its serial port. Bytes go straight between the two
    processes, with no pump between them; the line is not throttled (the HIL link in lockstep)."""

    kind = "pty"

    def __init__(self, baud: int):
        # The terminal end is kept open: our writes wait in the line until the firmware opens it.
        self._fd, self._slave, self.device = open_raw_pty()
        self.baud = baud
        self.port = None
        self.description = f"pty:{self.device}"

    def close(self) -> None:
        for fd in (self._fd, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
