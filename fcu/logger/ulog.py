"""A ULog file writer (PX4's log format, as pyulog, PX4 Flight Review and PlotJuggler read it).

File layout (little-endian), following PX4's dev_log/ulog_file_format:
  header   "ULog" 01 12 35, version 1, uint64 timestamp (us)
  'B'      flag bits (compat / incompat flags, no appended data)
  'F'      one format per topic: "name:type field;type[n] field;..."
  'I'      information (sys_name, ver_hw, ver_sw_release, ...)
  'P'      every parameter's value at the start ("int32_t NAME" / "float NAME")
  'A'      subscriptions (topic -> msg_id), then the data section:
  'D'      data: msg_id + the packed fields, uint64 timestamp first
  'L'      logged strings (level '0'..'7', timestamp, text), 'P' for parameter changes, 'S' sync

Nothing here touches the disk in the caller's time beyond appending to a buffer: full
chunks go to a writer thread (the control loop never waits for the file system), the
last one when the file is closed. Timestamps are whatever the caller passes (vehicle time).
"""

from __future__ import annotations

import queue
import struct
import threading

MAGIC = b"ULog\x01\x12\x35"
VERSION = 1
SYNC_MAGIC = bytes((0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12))
CHUNK_BYTES = 32 * 1024  # a buffer this full goes to the writer thread
_HDR = struct.Struct("<HB")
TYPE_CODES = {"int8_t": "b", "uint8_t": "B", "int16_t": "h", "uint16_t": "H", "int32_t": "i", "uint32_t": "I",
              "int64_t": "q", "uint64_t": "Q", "float": "f", "double": "d", "bool": "?", "char": "c"}
# MAV_SEVERITY 0..7 -> ULog log level, ASCII '0' (emergency) .. '7' (debug), as PX4 writes it.
LEVELS = b"01234567"


def field_struct(fields) -> struct.Struct:
    """fields: (type, name, count) triples -> the packed layout of a data message's fields."""
    return struct.Struct("<" + "".join(f"{n if n > 1 else ''}{TYPE_CODES[t]}" for t, _, n in fields))


def format_text(name: str, fields) -> str:
    return name + ":" + "".join(f"{t}[{n}] {f};" if n > 1 else f"{t} {f};" for t, f, n in fields)


class _FileWriter(threading.Thread):
    """Writes the chunks it is handed, in order; closes (with fsync) on None."""

    def __init__(self, path: str):
        super().__init__(name="fcuemu-ulog", daemon=True)
        self.f = open(path, "wb")  # noqa: SIM115 - closed by the thread
        self.q: queue.Queue = queue.Queue()
        self.error: OSError | None = None
        self.start()

    def run(self) -> None:
        f = self.f
        while True:
            item = self.q.get()
            try:
                if item is None:
                    f.flush()
                    import os

                    os.fsync(f.fileno())
                    f.close()
                    return
                if self.error is None:
                    f.write(item)
            except OSError as e:  # a full disk: keep the vehicle flying, report at close
                self.error = e
                if item is None:
                    return


class ULogWriter:
    def __init__(self, path: str, start_us: int, info: dict, params: dict):
        """info: key -> str | int; params: name -> int | float (int -> int32_t, float -> float)."""
        self.path = path
        self._buf = bytearray()
        self._thread = _FileWriter(path)
        self._formats: dict[str, struct.Struct] = {}
        self._ids: dict[str, int] = {}
        self.bytes_written = 0
        self.dropouts = 0
        buf = self._buf
        buf += MAGIC + bytes((VERSION,)) + struct.pack("<Q", start_us)
        self._msg(b"B", bytes(16) + bytes(24))
        self._info = info
        for key, value in info.items():
            self._msg(b"I", _key_value(key, value))
        for name, value in params.items():
            self._msg(b"P", _param(name, value))

    # -- definitions -----------------------------------------------------------------
    def add_topics(self, topics) -> list[int]:
        """(name, fields) pairs: every format (the definitions section), then every subscription
        (multi id 0), which opens the data section; returns the msg_ids for `data`."""
        for name, fields in topics:
            self._msg(b"F", format_text(name, fields).encode())
            self._formats[name] = field_struct(fields)
        ids = []
        for name, _ in topics:
            msg_id = self._ids[name] = len(self._ids)
            self._msg(b"A", struct.pack("<BH", 0, msg_id) + name.encode())
            ids.append(msg_id)
        return ids

    # -- data ----------------------------------------------------------------------------
    def data(self, msg_id: int, payload: bytes) -> None:
        n = len(payload) + 2
        self._buf += _HDR.pack(n, 0x44) + struct.pack("<H", msg_id) + payload
        if len(self._buf) >= CHUNK_BYTES:
            self._hand_off()

    def log_string(self, severity: int, t_us: int, text: str) -> None:
        level = LEVELS[min(7, max(0, severity))]
        self._msg(b"L", struct.pack("<BQ", level, t_us) + text.encode("utf-8", "replace")[:1000])

    def param(self, name: str, value) -> None:
        self._msg(b"P", _param(name, value))

    def sync(self) -> None:
        self._msg(b"S", SYNC_MAGIC)

    # -- the file ---------------------------------------------------------------------------
    def _msg(self, kind: bytes, payload: bytes) -> None:
        self._buf += _HDR.pack(len(payload), kind[0]) + payload

    def _hand_off(self) -> None:
        self._msg(b"S", SYNC_MAGIC)
        chunk = bytes(self._buf)
        self._buf.clear()
        self.bytes_written += len(chunk)
        self._thread.q.put(chunk)

    def close(self, wait_s: float = 5.0) -> OSError | None:
        """Hand over the rest, close the file; wait up to `wait_s` for the writer. Returns a write error."""
        if self._buf:
            chunk = bytes(self._buf)
            self._buf.clear()
            self.bytes_written += len(chunk)
            self._thread.q.put(chunk)
        self._thread.q.put(None)
        self._thread.join(wait_s)
        return self._thread.error


def _key_value(key: str, value) -> bytes:
    if isinstance(value, str):
        v = value.encode()
        k = f"char[{len(v)}] {key}".encode()
    elif isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"info {key}: str or int")
    elif value < 0 or value > 0xFFFFFFFF:
        k, v = f"int64_t {key}".encode(), struct.pack("<q", value)
    else:
        k, v = f"uint32_t {key}".encode(), struct.pack("<I", value)
    return bytes((len(k),)) + k + v


def _param(name: str, value) -> bytes:
    if isinstance(value, int) and not isinstance(value, bool):
        k, v = f"int32_t {name}".encode(), struct.pack("<i", value)
    else:
        k, v = f"float {name}".encode(), struct.pack("<f", float(value))
    return bytes((len(k),)) + k + v
