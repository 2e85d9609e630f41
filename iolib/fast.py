"""The fast path for the hot HIL messages: Encoder / Decoder for one MAVLink 2 message type (README.md)."""

from __future__ import annotations

import inspect
import struct
from operator import itemgetter

from pymavlink.dialects.v20 import common as mavlink

_HEADER = struct.Struct("<BBBBBBBHB")
_CRC = struct.Struct("<H")
_STX = mavlink.PROTOCOL_MARKER_V2

try:  # the CRC implementation pymavlink itself uses when it is installed
    from fastcrc.crc16 import mcrf4xx as _mcrf4xx
except ImportError:  # pragma: no cover - pymavlink's pure-Python CRC
    def _mcrf4xx(data: bytes, _init: int) -> int:  # (always called with pymavlink's start value 0xFFFF)
        return mavlink.x25crc(data).crc


def _layout(msg_class):
    """(wire position -> constructor index, wire field lengths) from pymavlink's class attributes."""
    orders = msg_class.orders  # constructor index -> wire position
    n = len(orders)
    wire_to_ctor = [orders.index(w) for w in range(n)]
    lengths = list(msg_class.lengths)  # per wire field: 1, or the array length
    return wire_to_ctor, lengths


class Encoder:
    """Pack `msg_class` messages (arguments in pymavlink's constructor order) with `mav`'s ids and seq."""

    def __init__(self, msg_class, mav):
        self.msg_class = msg_class
        self.mav = mav
        self.payload = msg_class.unpacker
        self.wire_to_ctor, self.lengths = _layout(msg_class)
        self.crc_extra = bytes((msg_class.crc_extra,))
        self.msgid = msg_class.id
        self.arrays = any(n > 1 for n in self.lengths)
        # Without arrays the wire order is a permutation of the arguments: one C call takes them
        # (a message of one field is its arguments).
        self._pick = None if self.arrays else itemgetter(*self.wire_to_ctor) if len(self.lengths) > 1 else tuple
        # The constructor's defaults (MAVLink 2 extension fields), for arguments left out.
        params = list(inspect.signature(msg_class.__init__).parameters.values())[1:]
        self.n_fields = len(params)
        self.n_required = sum(1 for p in params if p.default is inspect.Parameter.empty)
        self.defaults = tuple(None if p.default is inspect.Parameter.empty else p.default for p in params)

    def pack(self, *args) -> bytes:
        mav = self.mav
        if mav.signing.sign_outgoing:  # signing is pymavlink's business
            data = self.msg_class(*args).pack(mav)
            mav.seq = (mav.seq + 1) & 0xFF
            return data
        if len(args) != self.n_fields:
            if not self.n_required <= len(args) < self.n_fields:
                raise TypeError(f"{self.msg_class.msgname}: {len(args)} fields given, "
                                f"{self.n_required}..{self.n_fields} expected")
            args = args + self.defaults[len(args):]
        if self.arrays:
            values = []
            for w, n in zip(self.wire_to_ctor, self.lengths):
                if n > 1:
                    values.extend(args[w])
                else:
                    values.append(args[w])
        else:
            values = self._pick(args)
        payload = self.payload.pack(*values)
        # MAVLink 2 drops trailing zero bytes of the payload (at least one byte stays).
        payload = payload.rstrip(b"\x00") or payload[:1]
        seq = mav.seq
        mav.seq = (seq + 1) & 0xFF
        msgid = self.msgid
        head = _HEADER.pack(_STX, len(payload), 0, 0, seq, mav.srcSystem, mav.srcComponent, msgid & 0xFFFF,
                            msgid >> 16)
        body = head + payload
        return body + _CRC.pack(_mcrf4xx(body[1:] + self.crc_extra, 0xFFFF))


class Decoder:
    """Fields of a single unsigned MAVLink 2 frame of `msg_class`, or None (then use pymavlink)."""

    def __init__(self, msg_class):
        self.payload = msg_class.unpacker
        self.size = msg_class.unpacker.size
        self.wire_to_ctor, self.lengths = _layout(msg_class)
        self.crc_extra = bytes((msg_class.crc_extra,))
        self.msgid = msg_class.id
        self.names = msg_class.fieldnames
        n = len(self.lengths)
        # For each constructor field: its slice in the flat unpacked tuple.
        starts, pos = [], 0
        for length in self.lengths:
            starts.append(pos)
            pos += length
        ctor_of_wire = self.wire_to_ctor
        self.ctor_slices = [None] * n
        for w in range(n):
            self.ctor_slices[ctor_of_wire[w]] = (starts[w], self.lengths[w])
        self.arrays = any(length > 1 for length in self.lengths)
        # Without arrays a field is one value of the unpacked tuple: one C call picks them all
        # (a message of one field is its unpacked tuple).
        picks = [s for s, _ in self.ctor_slices]
        self._pick = None if self.arrays else itemgetter(*picks) if n > 1 else tuple

    def fields(self, data: bytes):
        """Constructor-order field values (arrays as lists), or None if `data` is not one valid frame."""
        if len(data) < 12 or data[0] != _STX:
            return None
        plen = data[1]
        if len(data) != plen + 12 or data[2] != 0:  # exactly one frame, no signature, no unknown flags
            return None
        if data[7] | (data[8] << 8) | (data[9] << 16) != self.msgid:
            return None
        if _mcrf4xx(data[1:10 + plen] + self.crc_extra, 0xFFFF) != data[10 + plen] | (data[11 + plen] << 8):
            return None
        payload = data[10:10 + plen]
        if plen < self.size:
            payload += bytes(self.size - plen)
        elif plen > self.size:
            payload = payload[:self.size]
        flat = self.payload.unpack(payload)
        if not self.arrays:
            return list(self._pick(flat))
        return [flat[s] if n == 1 else list(flat[s:s + n]) for s, n in self.ctor_slices]

    def split_last(self, data: bytes):
        """(head, fields): `data` ends with one valid frame of this message (MAVLink 2 trims the
        payload's trailing zeros, so its length is read from each candidate start), `head` being
        the bytes before it; or None. A byte stream's fast path: one write of a cycle's frames
        with this message last comes out of the reader's one read."""
        n = len(data)
        for plen in range(self.size, 0, -1):
            start = n - plen - 12
            if start < 0:
                continue
            if data[start] == _STX and data[start + 1] == plen:
                f = self.fields(data[start:])
                if f is not None:
                    return data[:start], f
        return None

    @staticmethod
    def header(data: bytes):
        """(seq, sysid, compid) of a frame accepted by `fields`."""
        return data[4], data[5], data[6]
