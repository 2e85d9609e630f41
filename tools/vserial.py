"""`fcuemu vserial`: a virtual null-modem cable, two ptys joined by a byte pump.

Each pty behaves as a serial device (pyserial, MAVProxy and mavsdk open it as
`/dev/pts/N`); bytes written to one come out of the other at no more than the
line's byte rate: baud / 10 bytes per second (8N1: start bit, 8 data bits, stop
bit), times `--rate-scale` (the launcher passes its speed factor, so the line
runs at its baud rate in *vehicle* time; with scale 0 it is not throttled).
The pump never drops bytes: when a direction's queue is full it stops reading,
and the writer's kernel buffer fills, exactly as a real UART applies
backpressure.
"""

from __future__ import annotations

import argparse
import json
import os
import select
import signal
import sys
import time

from fcuemu.iolib.transport import open_raw_pty

QUEUE_MAX = 65536


def open_pair():
    """Two raw ptys (`iolib.transport.open_raw_pty`); returns (master_a, slave_a, path_a, master_b, slave_b, path_b)."""
    return open_raw_pty() + open_raw_pty()


class Pump:
    def __init__(self, fd_a: int, fd_b: int, bytes_per_s: float):
        self.fds = (fd_a, fd_b)
        self.rate = bytes_per_s  # 0 = unthrottled
        self.queues = {fd_a: bytearray(), fd_b: bytearray()}  # bytes waiting to go *to* fd
        self.allowance = {fd_a: 0.0, fd_b: 0.0}
        self.moved = {fd_a: 0, fd_b: 0}
        self.last = time.monotonic()

    def other(self, fd: int) -> int:
        return self.fds[1] if fd == self.fds[0] else self.fds[0]

    def run(self, stop) -> None:
        while not stop():
            readable = [fd for fd in self.fds if len(self.queues[self.other(fd)]) < QUEUE_MAX]
            writable = [fd for fd in self.fds if self.queues[fd] and (self.rate == 0 or self.allowance[fd] >= 1)]
            waiting = any(self.queues[fd] for fd in self.fds)
            timeout = 0.5 if not waiting else (0.0005 if not writable else None)
            r, w, _ = select.select(readable, writable, [], timeout)
            now = time.monotonic()
            if self.rate:
                for fd in self.fds:
                    # A UART holds at most a few bytes of credit: idle time does not bank bandwidth.
                    self.allowance[fd] = min(self.allowance[fd] + (now - self.last) * self.rate,
                                             max(64.0, self.rate * 0.002))
            self.last = now
            for fd in r:
                try:
                    data = os.read(fd, 4096)
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:  # EIO: nobody has the other end open right now
                    data = b""
                if data:
                    self.queues[self.other(fd)].extend(data)
            for fd in self.fds:
                q = self.queues[fd]
                if not q:
                    continue
                n = len(q) if self.rate == 0 else min(len(q), int(self.allowance[fd]))
                if n <= 0:
                    continue
                try:
                    sent = os.write(fd, q[:n])
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:
                    sent = 0
                del q[:sent]
                self.moved[fd] += sent
                if self.rate:
                    self.allowance[fd] -= sent


def add_arguments(p: argparse.ArgumentParser) -> None:
    from fcuemu.iolib import argtypes as at

    p.add_argument("--baud", type=at.int_range(1, 100_000_000), default=921600,
                   help="line rate in bit/s (8N1: baud/10 bytes/s)")
    p.add_argument("--rate-scale", type=at.non_negative, default=1.0,
                   help="multiply the byte rate (the launcher's speed factor); 0 = unthrottled")


def run(args) -> int:
    if args.baud <= 0:
        print("vserial: --baud must be positive", file=sys.stderr)
        return 2
    ma, sa, pa, mb, sb, pb = open_pair()
    rate = args.baud / 10.0 * args.rate_scale
    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(1))
    signal.signal(signal.SIGINT, lambda *_: stopping.append(1))
    try:
        sys.stdout.write("@fcuemu " + json.dumps({"event": "ready", "process": "vserial", "a": pa, "b": pb,
                                                  "baud": args.baud, "pid": os.getpid()}) + "\n")
        print(f"{pa} <-> {pb}  ({args.baud} baud, {rate:.0f} bytes/s{' unthrottled' if rate == 0 else ''})",
              file=sys.stderr if not sys.stdout.isatty() else sys.stdout, flush=True)
        sys.stdout.flush()
    except BrokenPipeError:  # whoever started us is gone: nobody needs the pair
        return 0
    pump = Pump(ma, mb, rate)
    pump.run(lambda: bool(stopping))
    for fd in (ma, sa, mb, sb):
        os.close(fd)
    return 0


def main(argv=None) -> int:
    from fcuemu.iolib.argtypes import Parser

    p = Parser(prog="fcuemu vserial", description=__doc__.splitlines()[0])
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
