"""Streamed telemetry goes out on the fast path: byte-identical to pymavlink for every stream, and
signed links still signed by pymavlink."""

import math
import random

import pytest
from pymavlink.dialects.v20 import common as m

from fcuemu.fcu.mavlink.streams import STREAMS
from fcuemu.iolib.fast import Encoder

CLASSES = sorted({mod.CLASS for mod in STREAMS.values()}, key=lambda c: c.msgname)


def _value(t: str, rng: random.Random):
    if t == "float":
        return rng.choice([0.0, -0.0, 1.5, math.nan, math.inf, -math.inf, 3.4e38, 1e-45, rng.uniform(-1e4, 1e4),
                           rng.uniform(-1.0, 1.0), rng.uniform(-1e9, 1e9)])
    if t == "double":
        return rng.uniform(-1e12, 1e12)
    if t == "char":
        return rng.choice([b"", b"a", b"fcuemu"])
    bits = {"uint8_t": 8, "uint16_t": 16, "uint32_t": 32, "uint64_t": 64}.get(t)
    if bits:
        return rng.choice([0, 1, (1 << bits) - 1, rng.randrange(1 << bits)])
    sbits = {"int8_t": 8, "int16_t": 16, "int32_t": 32, "int64_t": 64}[t]
    return rng.choice([-(1 << (sbits - 1)), -1, 0, (1 << (sbits - 1)) - 1, rng.randrange(-(1 << (sbits - 1)), 1 << (sbits - 1))])


def _random_args(cls, rng: random.Random) -> list:
    lengths = [cls.lengths[cls.orders[i]] for i in range(len(cls.fieldnames))]
    args = []
    for t, n in zip(cls.fieldtypes, lengths):
        if n > 1 and t != "char":
            args.append([_value(t, rng) for _ in range(n)])
        else:
            args.append(_value(t, rng))
    return args


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.msgname)
def test_every_streamed_message_packs_byte_identical_to_pymavlink(cls):
    rng = random.Random(cls.id)
    ours = m.MAVLink(None, srcSystem=7, srcComponent=1)
    theirs = m.MAVLink(None, srcSystem=7, srcComponent=1)
    enc = Encoder(cls, ours)
    n_required = enc.n_required
    for i in range(2000):
        args = _random_args(cls, rng)
        if i % 11 == 0:  # all zeros: MAVLink 2's trailing-zero trimming keeps one byte
            args = [[0] * len(a) if isinstance(a, list) else (b"" if isinstance(a, bytes) else 0) for a in args]
        if i % 5 == 0 and n_required < len(args):  # extension fields left to the constructor's defaults
            args = args[:rng.randrange(n_required, len(args))]
        expected = cls(*args).pack(theirs)
        theirs.seq = (theirs.seq + 1) & 0xFF
        assert enc.pack(*args) == expected, (i, args)
    assert ours.seq == theirs.seq


def test_the_fast_path_refuses_too_few_fields():
    enc = Encoder(m.MAVLink_attitude_message, m.MAVLink(None, srcSystem=1, srcComponent=1))
    with pytest.raises(TypeError):
        enc.pack(1, 0.0, 0.0)


def test_a_signing_link_is_signed_by_pymavlink():
    key = bytes(range(32))

    def signer():
        mav = m.MAVLink(None, srcSystem=1, srcComponent=1)
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = 3
        mav.signing.timestamp = 1000
        return mav

    ours, theirs = signer(), signer()
    enc = Encoder(m.MAVLink_attitude_message, ours)
    args = (1234, 0.1, -0.2, 3.0, 0.01, 0.02, 0.03)
    for _ in range(3):
        expected = m.MAVLink_attitude_message(*args).pack(theirs)
        theirs.seq = (theirs.seq + 1) & 0xFF
        got = enc.pack(*args)
        assert got == expected and got[2] & 1  # MAVLINK_IFLAG_SIGNED
    rx = m.MAVLink(None)
    rx.signing.secret_key = key
    assert rx.decode(bytearray(got)).get_type() == "ATTITUDE"
