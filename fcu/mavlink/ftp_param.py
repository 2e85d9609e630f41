"""`@PARAM/param.pck`: every parameter as one virtual FTP file, in ArduPilot's packed format (PX4 serves it too).

MAVProxy and QGroundControl download it instead of PARAM_REQUEST_LIST when offered:

    header  uint16 magic 0x671B (0x671C with defaults), uint16 entries in this file, uint16 parameters in all
    entry   uint8 type | flags << 4   (3 int32, 4 float; flag 1: the default follows the value)
            uint8 common | (len - 1) << 4   (name bytes shared with the previous entry, bytes that follow)
            name suffix, value (4 bytes), default (4 bytes, with flag 1 only)

Zero bytes before an entry are padding, so that a value (and its default) never straddles
a block of BLOCK_BYTES, the burst read's packet size. Query `?start=N&count=N&withdefaults=0|1`
(count 0: all from start). Built once at open: a parameter set during the download does not
change the bytes a retried block returns.
"""

from __future__ import annotations

import struct

PATH = "@PARAM/param.pck"
MAGIC, MAGIC_DEFAULTS = 0x671B, 0x671C
TYPE_INT32, TYPE_FLOAT = 3, 4
BLOCK_BYTES = 239


def is_param_path(path: str) -> bool:
    return path == PATH or path.startswith(PATH + "?")


def _query(path: str) -> dict | None:
    out = {"start": 0, "count": 0, "withdefaults": 0}
    _, _, q = path.partition("?")
    for item in filter(None, q.split("&")):
        key, eq, value = item.partition("=")
        if key not in out or not eq or not value.isdigit() or len(value) > 6:
            return None
        out[key] = int(value)
    return out


def pack(params, path: str) -> bytes | None:
    """The file's bytes for this query, or None for a query PX4 refuses (bad key, empty range, ...)."""
    q = _query(path)
    names = params.names()
    if q is None or q["start"] >= len(names) or q["withdefaults"] > 1 or q["count"] >= 0xFFFF:
        return None
    chosen = names[q["start"]:]
    if q["count"]:
        chosen = chosen[:q["count"]]
    with_defaults = q["withdefaults"] == 1
    out = bytearray(struct.pack("<HHH", MAGIC_DEFAULTS if with_defaults else MAGIC, len(chosen), len(names)))
    prev = b""
    for name in chosen:
        d = params.defs[name]
        raw = name.encode()
        common = 0
        while common < min(len(raw) - 1, len(prev), 15) and raw[common] == prev[common]:
            common += 1
        suffix = raw[common:]
        fmt = "<i" if d.type == "INT32" else "<f"
        value = struct.pack(fmt, params[name])
        default = struct.pack(fmt, params.default(name))
        has_default = with_defaults and value != default
        data_len = 8 if has_default else 4
        packed_len = 2 + len(suffix) + data_len
        end_mod = (len(out) + packed_len) % BLOCK_BYTES
        if 0 < end_mod < data_len:
            out += bytes(data_len - end_mod)
        out.append((TYPE_INT32 if d.type == "INT32" else TYPE_FLOAT) | (0x10 if has_default else 0))
        out.append(common | (len(suffix) - 1) << 4)
        out += suffix + value + (default if has_default else b"")
        prev = raw
    return bytes(out)
