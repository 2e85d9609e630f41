"""Endpoint framing: resynchronization after garbage / bad CRC, splits across reads, counting."""

import random

from fcuemu.fcu.mavlink.dialect import mavlink as m
from fcuemu.fcu.mavlink.endpoint import Endpoint

_TX = m.MAVLink(None, srcSystem=200, srcComponent=1)


class _NoTransport:
    def recv(self):
        return b""


def frame(i):
    return m.MAVLink_param_request_read_message(1, 1, f"P{i}".encode(), -1).pack(_TX)


def test_nothing_valid_is_lost_and_each_corruption_counts_once():
    rng = random.Random(7)
    for trial in range(300):
        ep = Endpoint("t", _NoTransport(), 1)
        stream, corruptions = b"", 0
        for i in range(15):
            if rng.random() < 0.35:
                kind = rng.randrange(4)
                if kind == 0:
                    junk = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 50)))
                elif kind == 1:
                    junk = bytes(rng.choice((0xFD, 0xFE, 0xFF, 0x00)) for _ in range(rng.randrange(1, 30)))
                elif kind == 2:
                    bad = bytearray(frame(900 + i))
                    bad[rng.randrange(10, len(bad))] ^= 0x41
                    junk = bytes(bad)
                else:
                    junk = frame(800 + i)[:rng.randrange(1, 15)]  # truncated
                stream += junk
                corruptions += 1
            stream += frame(i)
        got, pos = [], 0
        while pos < len(stream):
            step = rng.randrange(1, 70)
            got += ep.parse(stream[pos:pos + step])
            pos += step
        assert [g.param_id for g in got] == [f"P{i}" for i in range(15)], trial
        assert ep.stats.rx_bad == corruptions, trial
        assert ep.stats.rx_msgs == 15


def test_long_garbage_does_not_grow_the_buffer():
    ep = Endpoint("t", _NoTransport(), 1)
    for _ in range(50):
        assert ep.parse(b"\xfd\xff\x00" + b"\x11" * 100) == []
        assert ep.mav.buf_len() <= 280
    assert [g.param_id for g in ep.parse(frame(1))] == ["P1"]
    assert ep.stats.rx_bad == 1 and ep.stats.rx_bad_bytes == 50 * 103


def test_sent_frames_carry_increasing_sequence_numbers():
    class Sink:
        def __init__(self):
            self.frames = []

        def send(self, data):
            self.frames.append(data)

    sink = Sink()
    ep = Endpoint("t", sink, 1)
    for _ in range(300):
        ep.send(m.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3))
    rx = Endpoint("r", _NoTransport(), 2)
    seqs = [msg.get_seq() for msg in rx.parse(b"".join(sink.frames))]
    assert seqs == [i & 0xFF for i in range(300)]
