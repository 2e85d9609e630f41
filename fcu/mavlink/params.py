"""The MAVLink parameter protocol (PX4 flavour: bytewise INT32 encoding, REAL32 floats).

- PARAM_REQUEST_LIST: every parameter as PARAM_VALUE with its index and the count,
  paced (a few per telemetry tick) so the list never starves other traffic, and on a
  bandwidth-limited link only while its radio's buffer is less than half full (PX4 checks
  the free transmit buffer the same way); a second request restarts the list for that link.
- PARAM_REQUEST_READ by name (index -1) or by index.
- PARAM_SET: validated by the registry; the echo carries the stored value (identical bits,
  same type), on every link (as PX4). A refused set (unknown, wrong type, out of range)
  answers the sender with PARAM_ERROR (MAV_PARAM_ERROR_*: MAVSDK maps it to DoesNotExist,
  ValueOutOfRange, TypeMismatch at once instead of retrying) and then with the unchanged
  value as PARAM_VALUE (for clients that only compare the echo), plus a STATUSTEXT saying why.
  A set the parameter file cannot store (a full disk) is refused the same way (PERMISSION_DENIED,
  a CRITICAL STATUSTEXT): the vehicle never holds a value its file does not.
- An unknown name or index in PARAM_REQUEST_READ gets PARAM_ERROR DOES_NOT_EXIST.
"""

from __future__ import annotations

import struct

from ..params import ParamError, INT32
from ..params.registry import ParamSaveError
from .dialect import mavlink as m

_I = struct.Struct("<i")
_F = struct.Struct("<f")
PER_TICK = 8  # PARAM_VALUEs per link per telemetry tick while listing (2000/s at 250 Hz)
VALUE_FRAME_BYTES = 64  # a PARAM_VALUE frame, signed, rounded up (pacing on slow links)
# MAV_PARAM_ERROR (pymavlink's enum stops at READ_ONLY; MAVSDK knows these numbers).
ERR_DOES_NOT_EXIST = 1
ERR_VALUE_OUT_OF_RANGE = 2
ERR_TYPE_MISMATCH = 7
ERR_NOT_STORED = m.MAV_PARAM_ERROR_PERMISSION_DENIED  # the parameter file could not be written (a full disk)


def encode(value, ptype: str) -> tuple[float, int]:
    """(float field, MAV_PARAM_TYPE) with PX4's bytewise encoding of INT32."""
    if ptype == INT32:
        return _F.unpack(_I.pack(int(value)))[0], m.MAV_PARAM_TYPE_INT32
    return float(value), m.MAV_PARAM_TYPE_REAL32


def decode(raw: float, mav_type: int):
    """The number a PARAM_SET means: bytewise for the integer types, plain for REAL32."""
    if mav_type == m.MAV_PARAM_TYPE_REAL32:
        return raw
    if mav_type in (m.MAV_PARAM_TYPE_INT32, m.MAV_PARAM_TYPE_UINT32, m.MAV_PARAM_TYPE_INT16,
                    m.MAV_PARAM_TYPE_UINT16, m.MAV_PARAM_TYPE_INT8, m.MAV_PARAM_TYPE_UINT8):
        return _I.unpack(_F.pack(raw))[0]
    raise ParamError(f"parameter type {mav_type} not supported (INT32 and REAL32 only)")


def _name(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return raw.split("\x00", 1)[0]


class ParamServer:
    def __init__(self, params, send_event):
        self.params = params
        self.send_event = send_event  # (severity, text) -> STATUSTEXT
        self._listing: dict = {}  # endpoint -> next index

    def value_msg(self, name: str):
        d = self.params.defs[name]
        raw, ptype = encode(self.params[name], d.type)
        return m.MAVLink_param_value_message(name.encode(), raw, ptype, len(self.params), self.params.index(name))

    def _error(self, ep, msg, name: str, index: int, code: int) -> None:
        ep.send(m.MAVLink_param_error_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                              name.encode()[:16], index, code))

    def handle(self, ep, msg) -> None:
        t = msg.get_type()
        if t == "PARAM_REQUEST_LIST":
            self._listing[ep] = 0
        elif t == "PARAM_REQUEST_READ":
            try:
                name = self.params.name_at(msg.param_index) if msg.param_index >= 0 else _name(msg.param_id)
                self.params.get(name)
            except ParamError as e:
                self._error(ep, msg, _name(msg.param_id), msg.param_index, ERR_DOES_NOT_EXIST)
                self.send_event(4, f"param read refused: {e}")
                return
            ep.send(self.value_msg(name))
        elif t == "PARAM_SET":
            name = _name(msg.param_id)
            if name not in self.params:
                self._error(ep, msg, name, -1, ERR_DOES_NOT_EXIST)
                self.send_event(4, f"param set refused: unknown parameter {name!r}")
                return
            d = self.params.defs[name]
            expected = m.MAV_PARAM_TYPE_INT32 if d.type == INT32 else m.MAV_PARAM_TYPE_REAL32
            code = 0
            try:
                if msg.param_type != expected:
                    code = ERR_TYPE_MISMATCH
                    raise ParamError(f"{name}: is {d.type}, set as MAV_PARAM_TYPE {msg.param_type}")
                code = ERR_VALUE_OUT_OF_RANGE
                self.params.set(name, decode(msg.param_value, msg.param_type))
                code = 0
            except ParamSaveError as e:
                self._error(ep, msg, name, self.params.index(name), ERR_NOT_STORED)
                self.send_event(2, f"param set refused: {e}")
            except ParamError as e:
                self._error(ep, msg, name, self.params.index(name), code or ERR_VALUE_OUT_OF_RANGE)
                self.send_event(4, f"param set refused: {e}")
            # Echo (new or unchanged value) on every link, as PX4 does.
            self.broadcast(self.value_msg(name))

    broadcast = None  # set by the VehicleInterface: send to all links

    def tick(self) -> None:
        """Continue any list transfers in progress."""
        if not self._listing:
            return
        names = self.params.names()
        for ep, i in list(self._listing.items()):
            n = PER_TICK
            room = getattr(getattr(ep, "transport", None), "bulk_room", None)
            if room is not None:  # a bandwidth-limited (emulated) link: never fill its radio's buffer
                n = min(n, room() // VALUE_FRAME_BYTES)
                if n <= 0:
                    continue
            end = min(len(names), i + n)
            for k in range(i, end):
                ep.send(self.value_msg(names[k]))
            if end >= len(names):
                del self._listing[ep]
            else:
                self._listing[ep] = end
