"""Putting frames onto a link as fast as its receiver takes them, and counting what the kernel dropped.

`UdpSender(port)` sends datagrams to 127.0.0.1:port, keeping the receiving socket's queue
(/proc/net/udp) under half its buffer, so the frames reach the program instead of overflowing
the queue; `drops()` is the kernel's count of datagrams that socket lost anyway. `PtySender`
writes a byte stream to a pty (a serial line), waiting for room. `send_for(sender, make, n, ...)`
sends `n` frames (or, with `rate`, paces them).
"""

from __future__ import annotations

import os
import select
import socket
import time

QUEUE_LIMIT = 96 * 1024  # bytes waiting in the receiver's socket before the sender waits


def udp_socket_state(port: int) -> tuple[int, int] | None:
    """(bytes queued, datagrams dropped) of the UDP socket bound to `port` on this host, from /proc/net/udp."""
    suffix = f":{port:04X}"
    try:
        with open("/proc/net/udp") as f:
            next(f)
            for line in f:
                parts = line.split()
                if parts[1].endswith(suffix):
                    return int(parts[4].split(":")[1], 16), int(parts[-1])
    except (OSError, StopIteration, ValueError, IndexError):
        pass
    return None


class UdpSender:
    def __init__(self, port: int, paced: bool = True):
        self.port = port
        self.addr = ("127.0.0.1", port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)
        self.paced = paced
        state = udp_socket_state(port)
        self.drops0 = state[1] if state else 0
        self._n = 0

    def send(self, data: bytes) -> None:
        self._n += 1
        if self.paced and self._n % 16 == 0:
            deadline = time.monotonic() + 30.0
            while time.monotonic() < deadline:
                state = udp_socket_state(self.port)
                if state is None or state[0] < QUEUE_LIMIT:
                    break
                time.sleep(0.0005)
        try:
            self.sock.sendto(data, self.addr)
        except (BlockingIOError, ConnectionRefusedError):
            pass

    def drops(self) -> int:
        state = udp_socket_state(self.port)
        return (state[1] - self.drops0) if state else 0

    def recv_all(self) -> list:
        """Every datagram the receiver sent back to us, waiting now."""
        out = []
        while True:
            try:
                out.append(self.sock.recv(65536, socket.MSG_DONTWAIT))
            except (BlockingIOError, InterruptedError, ConnectionRefusedError):
                return out

    def close(self) -> None:
        self.sock.close()


class PtySender:
    """A byte stream into a pty (the far end of a serial line), written as fast as it is read."""

    def __init__(self, device: str):
        import termios
        import tty

        self.fd = os.open(device, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        tty.setraw(self.fd)
        termios.tcflush(self.fd, termios.TCIOFLUSH)

    def send(self, data: bytes) -> None:
        view = memoryview(data)
        deadline = time.monotonic() + 30.0
        while view and time.monotonic() < deadline:
            try:
                view = view[os.write(self.fd, view):]
            except BlockingIOError:
                select.select([], [self.fd], [], 0.05)
        self.drain()

    def drain(self) -> None:
        """Read and drop what the vehicle sends back (its telemetry), so it never blocks on us."""
        while True:
            try:
                if not os.read(self.fd, 65536):
                    return
            except (BlockingIOError, OSError):
                return

    def drops(self) -> int:
        return 0

    def close(self) -> None:
        os.close(self.fd)


def send_frames(sender, make, n_frames: int, rate: float | None = None, stop=None) -> dict:
    """Send `n_frames` frames made by `make() -> (bytes, frames)`; paced at `rate` frames/s if given."""
    sent = datagrams = 0
    t0 = time.monotonic()
    while sent < n_frames and not (stop and stop()):
        data, k = make()
        sender.send(data)
        sent += k
        datagrams += 1
        if rate:
            ahead = sent / rate - (time.monotonic() - t0)
            if ahead > 0.002:
                time.sleep(ahead)
    wall = time.monotonic() - t0
    return {"frames": sent, "datagrams": datagrams, "wall_s": wall, "rate": sent / wall if wall > 0 else 0.0}
