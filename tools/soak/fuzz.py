"""Hostile MAVLink traffic, frame by frame: random bytes, random valid messages, damaged frames.

A `Fuzzer` makes datagrams of several frames each, drawn from four kinds:
  - noise: random bytes, sometimes seeded with MAVLink start bytes and plausible lengths;
  - valid: a message of any type of the common dialect with random field values (NaN, inf and
    extremes among them), MAVLink 2 or 1, from a random system and component;
  - damaged: a valid frame with a few bits flipped, truncated, or with its length byte changed;
  - spliced: the head of one frame joined to the tail of another.
Messages that command a vehicle (commands, mode and parameter sets, missions, setpoints, manual
control, signing set-up) are addressed to another system (`stranger_sysid`) unless `commanding`
is set, so the vehicle parses and routes them but a flight under fuzz is not flown by chance: its
hover error measures the parser and the loop, not random orders. Frames are only ever built by
pymavlink.
"""

from __future__ import annotations

import math
import os
import random

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

COMMANDING = {
    "COMMAND_LONG", "COMMAND_INT", "COMMAND_CANCEL", "SET_MODE", "PARAM_SET", "PARAM_EXT_SET", "MISSION_COUNT",
    "MISSION_ITEM", "MISSION_ITEM_INT", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT", "MISSION_WRITE_PARTIAL_LIST",
    "SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT", "SET_ATTITUDE_TARGET", "MANUAL_CONTROL",
    "SETUP_SIGNING", "SET_HOME_POSITION", "RC_CHANNELS_OVERRIDE", "SET_ACTUATOR_CONTROL_TARGET",
    "SET_GPS_GLOBAL_ORIGIN", "HIL_ACTUATOR_CONTROLS", "HIL_SENSOR", "HIL_GPS", "HIL_STATE_QUATERNION",
    "LOG_ERASE", "FILE_TRANSFER_PROTOCOL", "V2_EXTENSION", "TERRAIN_DATA",
}
TARGET_FIELDS = ("target_system", "target")
_INT_RANGES = {"int8_t": (-128, 127), "uint8_t": (0, 255), "int16_t": (-2**15, 2**15 - 1), "uint16_t": (0, 2**16 - 1),
               "int32_t": (-2**31, 2**31 - 1), "uint32_t": (0, 2**32 - 1), "int64_t": (-2**63, 2**63 - 1),
               "uint64_t": (0, 2**64 - 1)}
_SPECIAL_FLOATS = (0.0, -0.0, 1.0, -1.0, math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, 1e-45)


def message_classes() -> list:
    return sorted((c for n, c in vars(mavlink).items()
                   if n.startswith("MAVLink_") and n.endswith("_message") and isinstance(getattr(c, "id", None), int)
                   and c.id >= 0 and getattr(c, "fieldnames", None) is not None), key=lambda c: c.id)


class Fuzzer:
    def __init__(self, seed: int, stranger_sysid: int = 200, commanding: bool = False, target_sysid: int = 1):
        self.rng = random.Random(seed)
        self.classes = message_classes()
        self.stranger = stranger_sysid
        self.commanding = commanding
        self.target = target_sysid
        self.mavs = [mavlink.MAVLink(None, srcSystem=s, srcComponent=c) for s, c in
                     ((255, 190), (250, 191), (1, 1), (42, 7), (0, 0), (255, 0))]
        # Packing a random message costs pymavlink ~50 us: a pool of them is drawn from, and one slot
        # in 32 draws is packed afresh, so a million frames cost seconds, not minutes.
        self.pool = [self.pack_random() for _ in range(2048)]
        self.frames = {"noise": 0, "valid": 0, "damaged": 0, "spliced": 0}
        self._carry: bytes | None = None  # a frame that did not fit the last datagram

    # -- one frame of each kind -----------------------------------------------------------------
    def _value(self, ftype: str, length: int):
        r = self.rng
        if length:
            if ftype == "char":
                return r.randbytes(int(r.random() * (length + 1)))
            return [self._value(ftype, 0) for _ in range(length)]
        if ftype == "char":
            return r.randbytes(1)
        if ftype in ("float", "double"):
            return r.choice(_SPECIAL_FLOATS) if r.random() < 0.2 else r.uniform(-1e6, 1e6)
        lo, hi = _INT_RANGES[ftype]
        return r.choice((lo, hi, 0, 1)) if r.random() < 0.2 else r.randint(lo, hi)

    def valid(self) -> bytes:
        r = self.rng
        i = int(r.random() * len(self.pool))
        if r.random() < 1 / 32:
            self.pool[i] = self.pack_random()
        return self.pool[i]

    def pack_random(self) -> bytes:
        r = self.rng
        cls = r.choice(self.classes)
        name = cls.msgname if hasattr(cls, "msgname") else cls.name
        args = []
        for fname, ftype, n in zip(cls.fieldnames, cls.fieldtypes, cls.array_lengths):
            v = self._value(ftype, n)
            if fname in TARGET_FIELDS:
                if name in COMMANDING and not self.commanding:
                    v = self.stranger
                elif r.random() < 0.5:
                    v = self.target if r.random() < 0.7 else 0
            args.append(v)
        mav = r.choice(self.mavs)
        try:
            msg = cls(*args)
            buf = msg.pack(mav, force_mavlink1=r.random() < 0.1 and cls.id < 256)
        except Exception:  # noqa: BLE001 - values pymavlink cannot pack (out of a field's range): another draw
            return self.pack_random()
        mav.seq = (mav.seq + 1) & 0xFF
        return buf

    def noise(self) -> bytes:
        r = self.rng
        n = 1 + int(r.random() * 279)
        if n <= 3 or r.random() < 0.5:
            return r.randbytes(n)
        data = bytearray(r.randbytes(n))  # a start byte and a length, as a frame would begin
        k = int(r.random() * (n - 2))
        data[k] = 0xFD if r.random() < 0.5 else 0xFE
        data[k + 1] = int(r.random() * 256)
        return bytes(data)

    def damaged(self) -> bytes:
        r = self.rng
        pool = self.pool
        data = bytearray(pool[int(r.random() * len(pool))])
        how = r.random()
        n = len(data)
        if how < 0.6:
            for _ in range(1 + int(r.random() * 3)):
                data[int(r.random() * n)] ^= 1 << int(r.random() * 8)
        elif how < 0.8:
            data = data[:1 + int(r.random() * (n - 1))]
        else:
            data[1] = int(r.random() * 256)  # the length byte
        return bytes(data)

    def spliced(self) -> bytes:
        r, pool = self.rng, self.pool
        a, b = pool[int(r.random() * len(pool))], pool[int(r.random() * len(pool))]
        return a[:1 + int(r.random() * (len(a) - 1))] + b[int(r.random() * len(b)):]

    def frame(self) -> bytes:
        x = self.rng.random()
        kind = "noise" if x < 0.3 else "valid" if x < 0.6 else "damaged" if x < 0.9 else "spliced"
        self.frames[kind] += 1
        return getattr(self, kind)()

    def datagram(self, max_frames: int = 12, max_bytes: int = 1400) -> tuple[bytes, int]:
        """(bytes, frames in them): several frames, as a MAVLink datagram may carry."""
        parts, size = [], 0
        for _ in range(1 + int(self.rng.random() * max_frames)):
            f, self._carry = (self._carry, None) if self._carry is not None else (self.frame(), None)
            if parts and size + len(f) > max_bytes:
                self._carry = f
                break
            parts.append(f)
            size += len(f)
        return b"".join(parts), len(parts)
