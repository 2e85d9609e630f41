"""The fast path is byte-identical to pymavlink, both ways, and refuses what it does not handle."""

import math
import random

import pytest
from pymavlink.dialects.v20 import common as m

from fcuemu.iolib.fast import Decoder, Encoder

HOT = [m.MAVLink_hil_sensor_message, m.MAVLink_hil_actuator_controls_message]


def _random_args(cls, rng):
    args = []
    for name, t, n in zip(cls.fieldnames, cls.fieldtypes, [cls.lengths[cls.orders[i]] for i in range(len(cls.fieldnames))]):
        def one():
            if t == "float":
                return rng.choice([0.0, -0.0, 1.5, rng.uniform(-1e4, 1e4), rng.uniform(-1, 1), 1e-38])
            bits = {"uint8_t": 8, "uint16_t": 16, "uint32_t": 32, "uint64_t": 64}.get(t)
            if bits:
                return rng.choice([0, 1, (1 << bits) - 1, rng.randrange(1 << bits)])
            sbits = {"int8_t": 8, "int16_t": 16, "int32_t": 32, "int64_t": 64}[t]
            return rng.randrange(-(1 << (sbits - 1)), 1 << (sbits - 1))
        args.append([one() for _ in range(n)] if n > 1 else one())
    return args


@pytest.mark.parametrize("cls", HOT, ids=lambda c: c.msgname)
def test_encoder_is_byte_identical_to_pymavlink(cls):
    rng = random.Random(1)
    ours = m.MAVLink(None, srcSystem=7, srcComponent=51)
    theirs = m.MAVLink(None, srcSystem=7, srcComponent=51)
    enc = Encoder(cls, ours)
    for i in range(2000):
        args = _random_args(cls, rng)
        if i % 7 == 0:  # all zeros: the trailing-zero trimming keeps one byte
            args = [[0] * len(a) if isinstance(a, list) else 0 for a in args]
        expected = cls(*args).pack(theirs)
        theirs.seq = (theirs.seq + 1) & 0xFF
        assert enc.pack(*args) == expected
    assert ours.seq == theirs.seq


@pytest.mark.parametrize("cls", HOT, ids=lambda c: c.msgname)
def test_decoder_agrees_with_pymavlink(cls):
    rng = random.Random(2)
    tx = m.MAVLink(None, srcSystem=9, srcComponent=1)
    rx = m.MAVLink(None)
    dec = Decoder(cls)
    for _ in range(2000):
        frame = cls(*_random_args(cls, rng)).pack(tx)
        tx.seq = (tx.seq + 1) & 0xFF
        ref = rx.decode(bytearray(frame))
        got = dec.fields(frame)
        for name, value in zip(cls.fieldnames, got):
            expected = getattr(ref, name)
            if isinstance(expected, float) and math.isnan(expected):
                assert math.isnan(value)
            else:
                assert value == expected, name
        assert Decoder.header(frame) == (ref.get_seq(), 9, 1)


def test_decoder_refuses_what_it_does_not_handle():
    tx = m.MAVLink(None, srcSystem=1, srcComponent=1)
    dec = Decoder(m.MAVLink_hil_sensor_message)
    good = m.MAVLink_hil_sensor_message(1, *[0.5] * 13, 7, 0).pack(tx)
    assert dec.fields(good) is not None
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 1
    other = m.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(tx)
    for data in (bytes(bad_crc), good[:-1], good + good, other, good + b"\x00", b"", b"\xfd"):
        assert dec.fields(data) is None
    signer = m.MAVLink(None, srcSystem=1, srcComponent=1)
    signer.signing.secret_key = bytes(range(32))
    signer.signing.sign_outgoing = True
    signer.signing.link_id = 0
    signer.signing.timestamp = 1
    signed = m.MAVLink_hil_sensor_message(1, *[0.5] * 13, 7, 0).pack(signer)
    assert dec.fields(signed) is None


def test_split_last_finds_the_sample_ending_a_stream_read():
    """A serial line's cycle: GPS / battery frames, then HIL_SENSOR last (its trailing zeros trimmed
    to any length); the head goes to pymavlink unchanged, the sample's fields are pymavlink's."""
    rng = random.Random(3)
    tx = m.MAVLink(None, srcSystem=1, srcComponent=51)
    rx = m.MAVLink(None)
    dec = Decoder(m.MAVLink_hil_sensor_message)
    cls = m.MAVLink_hil_sensor_message
    for i in range(500):
        args = _random_args(cls, rng)
        if i % 3 == 0:  # trailing fields zero: a shorter payload
            k = rng.randrange(1, 4)
            args[-k:] = [0] * k
        head = b"".join(m.MAVLink_battery_status_message(0, 0, 0, 250, [3700] * 10, 100, 5, -1, 80).pack(tx)
                        for _ in range(i % 3))
        sensor = cls(*args).pack(tx)
        got = dec.split_last(head + sensor)
        assert got is not None and got[0] == head
        ref = rx.decode(bytearray(sensor))
        assert [getattr(ref, n) for n in cls.fieldnames] == got[1]
    other = m.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(tx)
    for data in (b"", other, sensor[:-1], sensor + other, sensor + b"\x00", bytes(30)):
        assert dec.split_last(data) is None


def test_encoder_defers_to_pymavlink_when_signing():
    a = m.MAVLink(None, srcSystem=1, srcComponent=1)
    for mav in (a,):
        mav.signing.secret_key = bytes(range(32))
        mav.signing.sign_outgoing = True
        mav.signing.link_id = 0
        mav.signing.timestamp = 1
    frame = Encoder(m.MAVLink_hil_sensor_message, a).pack(1, *[0.5] * 13, 7, 0)
    rx = m.MAVLink(None)
    rx.signing.secret_key = bytes(range(32))
    msg = rx.decode(bytearray(frame))
    assert msg.get_type() == "HIL_SENSOR" and msg.get_signed()
