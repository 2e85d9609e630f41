"""The parameter protocol, client side: read one, read all (with gap filling), set (with echo check).

- read: PARAM_REQUEST_READ by name -> PARAM_VALUE with that name (retried).
- list: PARAM_REQUEST_LIST -> PARAM_VALUE for every index; when the stream stalls,
  the missing indices are requested one by one (PARAM_REQUEST_READ by index), as
  QGroundControl does; progress is reported as (received, count).
- set: PARAM_SET with the parameter's own type -> the echoed PARAM_VALUE must carry the
  value we sent; a different echo is a refusal (the vehicle keeps its value and says
  why in a STATUSTEXT), no echo after the retries is a timeout.
"""

from __future__ import annotations

import struct
import time
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from ..files import paramfile
from ..link.connection import Link



# MAV_PARAM_ERROR (the common.xml enum; older pymavlink releases stop at READ_ONLY).
PARAM_ERROR_NAMES = {0: "NO_ERROR", 1: "DOES_NOT_EXIST", 2: "VALUE_OUT_OF_RANGE", 3: "PERMISSION_DENIED",
                     4: "COMPONENT_NOT_FOUND", 5: "READ_ONLY", 6: "TYPE_UNSUPPORTED", 7: "TYPE_MISMATCH",
                     8: "READ_FAIL"}


def _error_name(code: int) -> str:
    return PARAM_ERROR_NAMES.get(code, str(code))


class ParamError(RuntimeError):
    """A refused or unknown parameter; `reason` is the vehicle's STATUSTEXT, if it sent one."""

    def __init__(self, message: str, reason: str | None = None, timeout: bool = False):
        super().__init__(message + (f": {reason}" if reason else ""))
        self.reason = reason
        self.timeout = timeout


@dataclass(frozen=True)
class Param:
    name: str
    value: int | float
    ptype: int
    index: int
    count: int

    @property
    def type_name(self) -> str:
        return paramfile.TYPE_NAMES.get(self.ptype, str(self.ptype))

    def to_dict(self) -> dict:
        return {"name": self.name, "value": self.value, "type": self.type_name, "index": self.index}


def value_bytes(m) -> bytes:
    """The 4 bytes of PARAM_VALUE.param_value as they came on the wire (MAVLink 2 trims trailing zeros)."""
    buf = bytes(m.get_msgbuf())
    start, length = (10, buf[1]) if buf[0] == 0xFD else (6, buf[1])
    return buf[start:start + min(4, length)].ljust(4, b"\x00")


def _pid(name: str) -> bytes:
    return name.encode("ascii")[:16]


def _name(raw) -> str:
    if isinstance(raw, (bytes, bytearray)):
        raw = raw.decode("ascii", "replace")
    return raw.split("\x00", 1)[0]


class _RawParamSet(mavlink.MAVLink_param_set_message):
    """PARAM_SET whose value field is given as its 4 bytes (exact for every integer)."""

    def __init__(self, target_system, target_component, param_id, raw4: bytes, param_type):
        super().__init__(target_system, target_component, param_id, struct.unpack("<f", raw4)[0], param_type)
        self._raw4 = raw4

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        pid = self.param_id if isinstance(self.param_id, bytes) else self.param_id.encode()
        payload = self._raw4 + struct.pack("<BB16sB", self.target_system, self.target_component, pid, self.param_type)
        return self._pack(mav, self.crc_extra, payload, force_mavlink1=force_mavlink1)


class ParamClient:
    def __init__(self, link: Link, bytewise: bool = True, per_try_s: float = 0.7, retries: int = 3):
        self.link = link
        self.bytewise = bytewise
        self.per_try_s = per_try_s
        self.retries = retries
        self.cache: dict[str, Param] = {}

    # -- decoding ----------------------------------------------------------------------
    def decode(self, m) -> Param:
        value = paramfile.decode_bytes(value_bytes(m), m.param_type, self.bytewise)
        p = Param(_name(m.param_id), value, m.param_type, m.param_index, m.param_count)
        self.cache[p.name] = p
        return p

    def _target(self):
        v = self.link.vehicle
        return v.sysid, v.compid

    # -- read ----------------------------------------------------------------------------
    def read(self, name: str) -> Param:
        ts, tc = self._target()
        link = self.link
        texts, stop_texts = link.collect_texts()
        try:
            def value_of(m):
                if _name(m.param_id) != name:
                    return None
                if m.get_type() == "PARAM_ERROR":
                    link.wait_for(lambda: bool(texts), 0.2)  # the reason follows as STATUSTEXT
                    raise ParamError(f"{name}: PARAM_ERROR {_error_name(m.error)}", _reason(texts, name))
                return self.decode(m)

            with link.subscribe({"PARAM_VALUE", "PARAM_ERROR"}, ts) as sub:
                p = link.ask(sub, lambda: link.send(mavlink.MAVLink_param_request_read_message(ts, tc, _pid(name), -1)),
                             value_of, self.retries + 1, self.per_try_s,
                             lambda: any(name in t.text for t in texts))  # the vehicle said why it does not answer
                if p is not None:
                    return p
        finally:
            stop_texts()
        reason = _reason(texts, name)
        if reason:
            raise ParamError(f"cannot read {name}", reason)
        raise ParamError(f"no answer for parameter {name} (unknown to the vehicle?)", timeout=True)

    # -- list ----------------------------------------------------------------------------
    def fetch_all(self, progress=None, timeout: float = 120.0, stall_s: float = 0.5) -> dict[str, Param]:
        ts, tc = self._target()
        link = self.link
        by_index: dict[int, Param] = {}
        count = None
        t_end = time.monotonic() + timeout
        with link.subscribe({"PARAM_VALUE"}, ts) as sub:
            link.send(mavlink.MAVLink_param_request_list_message(ts, tc))
            list_requests = 1
            last_rx = time.monotonic()
            gap_rounds = 0
            while time.monotonic() < t_end:
                m = sub.get(min(stall_s, t_end - time.monotonic()))
                now = time.monotonic()
                if m is not None:
                    p = self.decode(m)
                    if 0 <= p.index < 65535:
                        if count is None or p.count != count:
                            count = p.count
                        if p.index not in by_index:
                            by_index[p.index] = p
                            if progress:
                                progress(len(by_index), count)
                            last_rx = now
                    if count is not None and len(by_index) >= count:
                        break
                    continue
                link.check_alive()
                if now - last_rx < stall_s:
                    continue
                if count is None:  # nothing yet: ask again
                    if list_requests >= 4:
                        break
                    link.send(mavlink.MAVLink_param_request_list_message(ts, tc))
                    list_requests += 1
                    last_rx = now
                    continue
                missing = [i for i in range(count) if i not in by_index]
                if not missing:
                    break
                gap_rounds += 1
                if gap_rounds > 20:
                    break
                for i in missing[:40]:
                    link.send(mavlink.MAVLink_param_request_read_message(ts, tc, b"", i))
                last_rx = now
        if count is None:
            raise ParamError("no parameters received (PARAM_REQUEST_LIST unanswered)", timeout=True)
        if len(by_index) < count:
            raise ParamError(f"parameter list incomplete: {len(by_index)} of {count} received", timeout=True)
        return {p.name: p for p in sorted(by_index.values(), key=lambda p: p.index)}

    # -- set -----------------------------------------------------------------------------
    def set(self, name: str, value, ptype: int | None = None) -> Param:
        if ptype is None:
            cached = self.cache.get(name)
            ptype = cached.ptype if cached is not None else self.read(name).ptype
        v = paramfile.coerce(value, ptype)
        raw4 = paramfile.encode_bytes(v, ptype, self.bytewise)
        ts, tc = self._target()
        link = self.link
        texts, stop_texts = link.collect_texts()
        echo = None
        try:
            def echo_of(m):
                if _name(m.param_id) != name:
                    return None
                if m.get_type() == "PARAM_ERROR":
                    link.wait_for(lambda: bool(texts), 0.2)
                    raise ParamError(f"set {name} refused: PARAM_ERROR {_error_name(m.error)}", _reason(texts, name))
                return self.decode(m)

            with link.subscribe({"PARAM_VALUE", "PARAM_ERROR"}, ts) as sub:
                # Refused without an echo (e.g. an unknown name) and said so: no point retrying.
                echo = link.ask(sub, lambda: link.send(_RawParamSet(ts, tc, _pid(name), raw4, ptype)), echo_of,
                                self.retries + 1, self.per_try_s, lambda: any(name in t.text for t in texts))
                if echo is not None and not paramfile.same_value(echo.value, v, echo.ptype):
                    link.wait_for(lambda: bool(texts), 0.3)
        finally:
            stop_texts()
        if echo is None:
            reason = _reason(texts, name)
            if reason:
                raise ParamError(f"set {name} refused", reason)
            raise ParamError(f"no echo for PARAM_SET {name}", timeout=True)
        if not paramfile.same_value(echo.value, v, echo.ptype):
            raise ParamError(f"set {name} = {paramfile.format_value(v, ptype)} refused, the vehicle kept "
                             f"{paramfile.format_value(echo.value, echo.ptype)}", _reason(texts, name))
        return echo


def _reason(texts, name: str) -> str | None:
    for t in reversed(texts):
        if name in t.text:
            return t.text
    for t in reversed(texts):
        if "param" in t.text.lower():
            return t.text
    return None
