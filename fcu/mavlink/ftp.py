"""MAVLink FTP (FILE_TRANSFER_PROTOCOL) over the state folder's root, as PX4's mavlink_ftp serves it.

Payload: uint16 seq, uint8 session, opcode, size, req_opcode, burst_complete, padding,
uint32 offset, data[239]. Every request is answered with ACK (opcode 128) or NAK (129,
data[0] = error, data[1] = errno for FAIL_ERRNO), seq = the request's + 1, req_opcode =
the request's opcode. A request whose seq + 1 equals the last small reply's seq is a
retransmission: the reply is sent again, the operation is not repeated (as PX4).

Supported: list (F name\\tsize / D name entries from an entry offset), open read-only /
write-only / create (one session per link, PX4's limit), read, burst read (streamed by the
`transfers` task, burst_complete every ~35 kB, NAK EOF at the end), write, terminate / reset
sessions, remove file / directory, create directory, rename, truncate, CRC32 (PX4's crc32part;
computed over several ticks), and `@PARAM/param.pck` (ftp_param.py).

Paths are relative to the root ("/" is the root; PX4's /fs/microsd is below it). Refused
with NAK FILE_PROTECTED: a path with a ".." component, a path through a symbolic link, and
writing / removing / renaming the parameter file. A vehicle without a state folder has no
root: every path is FILE_NOT_FOUND. Hostile input (a size beyond 239, unknown opcodes, bad
sessions, offsets past the end, writes past MAX_FILE_BYTES) gets PX4's NAKs; nothing here
blocks: reads are one packet per request, bursts and CRCs advance per tick.
"""

from __future__ import annotations

import errno
import os
import struct
import time
import zlib

from fcuemu.iolib.fast import Encoder

from . import ftp_param
from .dialect import mavlink as m

HDR = struct.Struct("<HBBBBBBI")
MAX_DATA = 239
(OP_NONE, OP_TERMINATE, OP_RESET, OP_LIST, OP_OPEN_RO, OP_READ, OP_CREATE, OP_WRITE, OP_REMOVE_FILE, OP_MKDIR,
 OP_RMDIR, OP_OPEN_WO, OP_TRUNCATE, OP_RENAME, OP_CRC32, OP_BURST) = range(16)
ACK, NAK = 128, 129
(ERR_NONE, ERR_FAIL, ERR_FAIL_ERRNO, ERR_INVALID_DATA_SIZE, ERR_INVALID_SESSION, ERR_NO_SESSIONS, ERR_EOF,
 ERR_UNKNOWN_COMMAND, ERR_FILE_EXISTS, ERR_FILE_PROTECTED, ERR_FILE_NOT_FOUND) = range(11)
MAX_FILE_BYTES = 64 * 1024 * 1024  # writes and truncates beyond this are refused (EFBIG)
BURST_CHUNK_BYTES = 35000          # PX4: a burst reports burst_complete after this much
SESSION_IDLE_S = 10.0              # PX4 closes a session without activity
CRC_BYTES_PER_TICK = 256 * 1024
FRAME_BYTES = 266


def mavlink_crc32(data: bytes, crc: int = 0) -> int:
    """MAVLink FTP's CRC32 (PX4's crc32part, MAVSDK's Crc32): the reflected 0xEDB88320 CRC, started at 0
    and without zlib's final inversion."""
    return zlib.crc32(data, crc ^ 0xFFFFFFFF) ^ 0xFFFFFFFF


class FtpError(Exception):
    def __init__(self, code: int, err: int = 0):
        super().__init__(code, err)
        self.code, self.err = code, err


def _os_error(e: OSError) -> FtpError:
    if e.errno == errno.ENOENT:
        return FtpError(ERR_FILE_NOT_FOUND)
    if e.errno == errno.EEXIST:
        return FtpError(ERR_FILE_EXISTS)
    return FtpError(ERR_FAIL_ERRNO, (e.errno or errno.EIO) & 0xFF)


class _Session:
    __slots__ = ("fh", "data", "size", "writable", "burst", "burst_ofs", "burst_seq", "burst_sent", "target",
                 "last_use")

    def __init__(self, fh, data, size, writable):
        self.fh, self.data, self.size, self.writable = fh, data, size, writable
        self.burst = False
        self.burst_ofs = self.burst_seq = self.burst_sent = 0
        self.target = (0, 0)
        self.last_use = time.monotonic()

    def read(self, ofs: int, n: int) -> bytes:
        if self.data is not None:
            return self.data[ofs:ofs + n]
        self.fh.seek(ofs)
        return self.fh.read(n)

    def close(self) -> None:
        if self.fh is not None:
            self.fh.close()
            self.fh = None


class FtpServer:
    MESSAGES = ("FILE_TRANSFER_PROTOCOL",)

    def __init__(self, root: str | None, params, protected=()):
        self.root = os.path.realpath(root) if root else None
        self.params = params
        self.protected = {os.path.realpath(p) for p in protected}
        self.sessions: dict = {}    # endpoint -> _Session
        self.last_reply: dict = {}  # endpoint -> (seq, payload bytes)
        self.crc_jobs: dict = {}    # endpoint -> [fh, crc, header fields, target]
        self._encoders: dict = {}   # endpoint -> burst packets on the fast path (iolib/fast.py)
        self.stats = {"requests": 0, "naks": 0, "burst_packets": 0, "bytes_read": 0}

    @property
    def active(self) -> bool:
        return bool(self.crc_jobs) or bool(self.sessions) and any(s.burst for s in self.sessions.values())

    # -- paths ---------------------------------------------------------------------------------
    def resolve(self, text: str) -> str:
        """The real path of a client's path inside the root, or FtpError."""
        if self.root is None:
            raise FtpError(ERR_FILE_NOT_FOUND)
        parts = [p for p in text.replace("\\", "/").split("/") if p not in ("", ".")]
        if ".." in parts:
            raise FtpError(ERR_FILE_PROTECTED)
        path = os.path.join(self.root, *parts)
        # A symbolic link anywhere on the way could lead outside: refuse every one.
        probe = self.root
        for p in parts:
            probe = os.path.join(probe, p)
            if os.path.islink(probe):
                raise FtpError(ERR_FILE_PROTECTED)
        real = os.path.realpath(path)
        if real != self.root and not real.startswith(self.root + os.sep):
            raise FtpError(ERR_FILE_PROTECTED)
        return real

    def _writable(self, text: str) -> str:
        if ftp_param.is_param_path(text):
            raise FtpError(ERR_FILE_PROTECTED)
        path = self.resolve(text)
        if path in self.protected or path == self.root:
            raise FtpError(ERR_FILE_PROTECTED)
        return path

    # -- requests ------------------------------------------------------------------------------
    def handle(self, ep, msg) -> None:
        raw = bytes(msg.payload).ljust(HDR.size + MAX_DATA, b"\0")
        seq, session, opcode, size, _, _, _, offset = HDR.unpack_from(raw)
        data = raw[HDR.size:HDR.size + min(size, MAX_DATA)]
        target = (msg.get_srcSystem(), msg.get_srcComponent())
        self.stats["requests"] += 1
        last = self.last_reply.get(ep)
        if last is not None and (seq + 1) & 0xFFFF == last[0]:
            ep.send(m.MAVLink_file_transfer_protocol_message(0, *target, last[1]))
            return
        reply_data, reply_size, reply_session, reply_offset = b"", 0, session, offset
        try:
            if size > MAX_DATA:
                raise FtpError(ERR_INVALID_DATA_SIZE)
            result = self._dispatch(ep, opcode, session, offset, size, data, target, seq)
            if result is None:  # streamed (burst) or answered later (CRC)
                return
            reply_data, reply_session = result
            reply_size = len(reply_data)
            code = ACK
        except FtpError as e:
            code = NAK
            reply_data = bytes((e.code, e.err)) if e.code == ERR_FAIL_ERRNO else bytes((e.code,))
            reply_size = len(reply_data)
            self.stats["naks"] += 1
        self._reply(ep, target, (seq + 1) & 0xFFFF, reply_session, code, reply_size, opcode, 0, reply_offset,
                    reply_data)

    def _reply(self, ep, target, seq, session, code, size, req_opcode, burst_complete, offset, data,
               cache: bool = True) -> None:
        payload = HDR.pack(seq, session, code, size, req_opcode, burst_complete, 0, offset) + data
        payload = payload.ljust(HDR.size + MAX_DATA, b"\0")
        if not cache:  # a stream packet: batched with the tick's others, packed on the fast path
            enc = self._encoders.get(ep)
            if enc is None:
                enc = self._encoders[ep] = Encoder(m.MAVLink_file_transfer_protocol_message, ep.mav)
            ep.queue_packed(enc.pack(0, target[0], target[1], payload))
            return
        if size <= 4:  # small replies are remembered for a retransmitted request (PX4)
            self.last_reply[ep] = (seq, payload)
        ep.send(m.MAVLink_file_transfer_protocol_message(0, target[0], target[1], payload))

    def _session(self, ep, session: int) -> _Session:
        s = self.sessions.get(ep)
        if s is None or session != 0:
            raise FtpError(ERR_INVALID_SESSION)
        s.last_use = time.monotonic()
        return s

    def _dispatch(self, ep, op, session, offset, size, data, target, seq):
        text = data.split(b"\0", 1)[0].decode("utf-8", "replace")
        if op == OP_NONE:
            return b"", session
        if op == OP_TERMINATE:
            s = self._session(ep, session)
            s.close()
            del self.sessions[ep]
            return b"", session
        if op == OP_RESET:
            s = self.sessions.pop(ep, None)
            if s is not None:
                s.close()
            return b"", session
        if op == OP_LIST:
            return self._list(text, offset), session
        if op in (OP_OPEN_RO, OP_OPEN_WO, OP_CREATE):
            return self._open(ep, op, text), 0
        if op == OP_READ:
            s = self._session(ep, session)
            if offset >= s.size:
                raise FtpError(ERR_EOF)
            chunk = self._read(s, offset)
            return chunk, session
        if op == OP_BURST:
            s = self._session(ep, session)
            if offset >= s.size:
                raise FtpError(ERR_EOF)
            s.burst, s.burst_ofs, s.burst_seq, s.burst_sent, s.target = True, offset, (seq + 1) & 0xFFFF, 0, target
            self.last_reply.pop(ep, None)  # stream packets are not replies to remember
            return None
        if op == OP_WRITE:
            s = self._session(ep, session)
            if not s.writable:
                raise FtpError(ERR_FAIL_ERRNO, errno.EBADF)
            if offset + size > MAX_FILE_BYTES:
                raise FtpError(ERR_FAIL_ERRNO, errno.EFBIG)
            try:
                s.fh.seek(offset)
                s.fh.write(data)
                s.fh.flush()
            except OSError as e:
                raise _os_error(e) from None
            s.size = max(s.size, offset + size)
            return struct.pack("<I", size), session
        if op == OP_REMOVE_FILE:
            return self._fs(lambda: os.unlink(self._writable(text)))
        if op == OP_MKDIR:
            return self._fs(lambda: os.mkdir(self._writable(text)))
        if op == OP_RMDIR:
            return self._fs(lambda: os.rmdir(self._writable(text)))
        if op == OP_TRUNCATE:
            if offset > MAX_FILE_BYTES:
                raise FtpError(ERR_FAIL_ERRNO, errno.EFBIG)
            return self._fs(lambda: os.truncate(self._writable(text), offset))
        if op == OP_RENAME:
            names = data.split(b"\0")
            if len(names) < 2 or not names[0] or not names[1]:
                raise FtpError(ERR_FAIL_ERRNO, errno.EINVAL)
            old, new = (n.decode("utf-8", "replace") for n in names[:2])
            return self._fs(lambda: os.rename(self._writable(old), self._writable(new)))
        if op == OP_CRC32:
            path = self.resolve(text)
            try:
                fh = open(path, "rb")  # noqa: SIM115 - read over several ticks
            except OSError as e:
                raise _os_error(e) from None
            old = self.crc_jobs.pop(ep, None)
            if old is not None:
                old[0].close()
            self.crc_jobs[ep] = [fh, 0, (seq + 1) & 0xFFFF, session, target]
            return None
        raise FtpError(ERR_UNKNOWN_COMMAND)

    def _fs(self, action):
        try:
            action()
        except FtpError:
            raise
        except OSError as e:
            raise _os_error(e) from None
        return b"", 0

    def _read(self, s: _Session, offset: int) -> bytes:
        try:
            chunk = s.read(offset, MAX_DATA)
        except OSError as e:
            raise _os_error(e) from None
        self.stats["bytes_read"] += len(chunk)
        return chunk

    def _open(self, ep, op, text: str) -> bytes:
        if ep in self.sessions:
            raise FtpError(ERR_NO_SESSIONS)
        if op == OP_OPEN_RO and ftp_param.is_param_path(text):
            packed = ftp_param.pack(self.params, text)
            if packed is None:
                raise FtpError(ERR_FAIL)
            self.sessions[ep] = _Session(None, packed, len(packed), False)
            return struct.pack("<I", len(packed))
        path = self.resolve(text) if op == OP_OPEN_RO else self._writable(text)
        if os.path.isdir(path):
            raise FtpError(ERR_FAIL_ERRNO, errno.EISDIR)
        try:
            if op == OP_OPEN_RO:
                fh = open(path, "rb")  # noqa: SIM115 - the session owns it
            else:
                fd = os.open(path, os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if op == OP_CREATE else 0), 0o666)
                fh = os.fdopen(fd, "r+b" if op == OP_OPEN_WO else "wb")
            size = os.fstat(fh.fileno()).st_size
        except OSError as e:
            raise _os_error(e) from None
        self.sessions[ep] = _Session(fh, None, size, op != OP_OPEN_RO)
        return struct.pack("<I", size)

    def _list(self, text: str, offset: int) -> bytes:
        path = self.resolve(text)
        try:
            names = sorted(os.listdir(path))
        except NotADirectoryError:
            raise FtpError(ERR_FAIL_ERRNO, errno.ENOTDIR) from None
        except OSError as e:
            raise _os_error(e) from None
        entries = []
        for name in names:
            full = os.path.join(path, name)
            if os.path.islink(full):
                continue  # never offered: a link could lead outside the root
            if os.path.isdir(full):
                entries.append(b"D" + name.encode("utf-8", "replace"))
            elif os.path.isfile(full):
                try:
                    size = os.path.getsize(full)
                except OSError:
                    continue
                entries.append(b"F" + f"{name}\t{size}".encode("utf-8", "replace"))
        if offset >= len(entries) and offset != 0:
            raise FtpError(ERR_EOF)
        out = bytearray()
        for e in entries[offset:]:
            if len(out) + len(e) + 1 > MAX_DATA:
                break
            out += e + b"\0"
        return bytes(out)

    # -- per tick: bursts, CRCs, idle sessions ----------------------------------------------------
    def pump(self, ep, room_bytes: int) -> int:
        used = 0
        job = self.crc_jobs.get(ep)
        if job is not None:
            self._crc_step(ep, job)
        s = self.sessions.get(ep)
        if s is None:
            return 0
        if not s.burst and time.monotonic() - s.last_use > SESSION_IDLE_S:
            s.close()
            del self.sessions[ep]
            return 0
        while s.burst and used + FRAME_BYTES <= room_bytes:
            s.last_use = time.monotonic()
            seq = s.burst_seq
            s.burst_seq = (seq + 1) & 0xFFFF
            used += FRAME_BYTES
            if s.burst_ofs >= s.size:
                s.burst = False
                self._reply(ep, s.target, seq, 0, NAK, 1, OP_BURST, 0, s.burst_ofs, bytes((ERR_EOF,)), False)
                break
            try:
                chunk = s.read(s.burst_ofs, MAX_DATA)
            except OSError as e:
                s.burst = False
                err = _os_error(e)
                self._reply(ep, s.target, seq, 0, NAK, 2, OP_BURST, 0, s.burst_ofs, bytes((err.code, err.err)), False)
                break
            ofs = s.burst_ofs
            s.burst_ofs += len(chunk)
            s.burst_sent += len(chunk)
            complete = 0
            if s.burst_sent > BURST_CHUNK_BYTES or not chunk:
                complete, s.burst = 1, False
            self.stats["burst_packets"] += 1
            self.stats["bytes_read"] += len(chunk)
            self._reply(ep, s.target, seq, 0, ACK, len(chunk), OP_BURST, complete, ofs, chunk, False)
        return used

    def _crc_step(self, ep, job) -> None:
        fh, crc, seq, session, target = job
        try:
            block = fh.read(CRC_BYTES_PER_TICK)
        except OSError as e:
            fh.close()
            del self.crc_jobs[ep]
            err = _os_error(e)
            self._reply(ep, target, seq, session, NAK, 2, OP_CRC32, 0, 0, bytes((err.code, err.err)))
            return
        crc = mavlink_crc32(block, crc)
        if len(block) == CRC_BYTES_PER_TICK:
            job[1] = crc
            return
        fh.close()
        del self.crc_jobs[ep]
        self._reply(ep, target, seq, session, ACK, 4, OP_CRC32, 0, 0, struct.pack("<I", crc & 0xFFFFFFFF))

    def close(self) -> None:
        for s in self.sessions.values():
            s.close()
        for job in self.crc_jobs.values():
            job[0].close()
        self.sessions.clear()
        self.crc_jobs.clear()
