"""The session's .tlog: every frame received and sent, stamped with the wall clock.

pymavlink's format (8-byte big-endian unix time in microseconds, then the frame), written by
iolib's TlogWriter, readable by mavlogdump.py, MAVExplorer and QGroundControl. Frames the
codec sends come through its send callback; the link hands over the frames it sends as bytes
and every frame it receives.
"""

from __future__ import annotations

import sys

from fcuemu.iolib.tlog import TlogWriter


class SessionTlog:
    def __init__(self, path: str, mav):
        self.writer = TlogWriter(path, on_error=lambda text: sys.stderr.write(f"gcs: session log {text}\n"))
        mav.set_send_callback(self._on_sent)

    def _on_sent(self, msg, *args, **kwargs) -> None:
        self.writer.write(msg.get_msgbuf())

    def sent(self, buf: bytes) -> None:
        self.writer.write(buf)

    def received(self, buf: bytes, t_us: int) -> None:
        self.writer.write(buf, t_us)

    def close(self) -> None:
        self.writer.close()
