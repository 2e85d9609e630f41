"""The MAVLink shell (SERIAL_CONTROL, device SERIAL_CONTROL_DEV_SHELL), as PX4's mavlink_shell: an nsh-like console.

A client (MAVSDK `shell`, QGroundControl's MAVLink console, PX4's mavlink_shell.py) sends
SERIAL_CONTROL with device 10 (SHELL), flags RESPOND (| EXCLUSIVE), count bytes of input in
`data`; the vehicle answers with SERIAL_CONTROL, flags REPLY, the output in chunks of 70
bytes, addressed to the client. Input is echoed as a terminal would; a line (ended by CR or
LF) runs one command (shell_commands.py) and a new prompt `nsh> ` follows. As PX4: the first
message opens the shell (banner and prompt), a message without RESPOND runs its input and
closes the shell, messages for other devices or flagged REPLY are ignored, `count` beyond
the 70 data bytes is clamped. One shell per link; output is sent by the `transfers` task,
paced to the link.
"""

from __future__ import annotations

from .dialect import mavlink as m
from .shell_commands import COMMANDS, run_line

DEV_SHELL = m.SERIAL_CONTROL_DEV_SHELL
FLAG_REPLY = m.SERIAL_CONTROL_FLAG_REPLY
FLAG_RESPOND = m.SERIAL_CONTROL_FLAG_RESPOND
DATA_LEN = 70
FRAME_BYTES = 91
PROMPT = "nsh> "
BANNER = "\nNuttShell (NSH) fcuemu\n" + PROMPT
MAX_LINE = 1024
MAX_PENDING_OUT = 256 * 1024  # output beyond this is dropped (a client that never reads)


class _Console:
    __slots__ = ("line", "out", "target", "prev_cr")

    def __init__(self, target):
        self.line = bytearray()
        self.out = bytearray()
        self.target = target
        self.prev_cr = False

    def write(self, text: str) -> None:
        if len(self.out) < MAX_PENDING_OUT:
            self.out += text.encode("utf-8", "replace")


class ShellServer:
    MESSAGES = ("SERIAL_CONTROL",)

    def __init__(self, env):
        self.env = env  # shell_commands.ShellEnv: what the commands may use
        self.consoles: dict = {}  # endpoint -> _Console
        self.stats = {"lines": 0, "bytes_out": 0}

    @property
    def active(self) -> bool:
        return bool(self.consoles) and any(c.out for c in self.consoles.values())

    def handle(self, ep, msg) -> None:
        if msg.device != DEV_SHELL or msg.flags & FLAG_REPLY:
            return
        target = (msg.get_srcSystem(), msg.get_srcComponent())
        c = self.consoles.get(ep)
        if c is None:
            c = self.consoles[ep] = _Console(target)
            c.write(BANNER)
        c.target = target
        n = max(0, min(msg.count, DATA_LEN))
        for b in bytes(msg.data[:n]):
            self._byte(c, b)
        if not msg.flags & FLAG_RESPOND:  # the client no longer listens: PX4 closes the shell
            del self.consoles[ep]

    def _byte(self, c: _Console, b: int) -> None:
        if b in (0x0D, 0x0A):
            if b == 0x0A and c.prev_cr:  # CR LF is one line end
                c.prev_cr = False
                return
            c.prev_cr = b == 0x0D
            c.write("\n")
            line = c.line.decode("utf-8", "replace")
            c.line.clear()
            self.stats["lines"] += 1
            out = run_line(self.env, line)
            if out:
                c.write(out if out.endswith("\n") else out + "\n")
            c.write(PROMPT)
            return
        c.prev_cr = False
        if b in (0x08, 0x7F):  # backspace
            if c.line:
                c.line.pop()
                c.write("\b \b")
            return
        if b == 0x03:  # Ctrl-C: drop the line
            c.line.clear()
            c.write("^C\n" + PROMPT)
            return
        if b < 0x20 and b != 0x09:
            return
        if len(c.line) < MAX_LINE:
            c.line.append(b)
            c.out.append(b)  # echo

    def pump(self, ep, room_bytes: int) -> int:
        c = self.consoles.get(ep)
        if c is None or not c.out:
            return 0
        used = 0
        while c.out and used + FRAME_BYTES <= room_bytes:
            chunk = bytes(c.out[:DATA_LEN])
            del c.out[:DATA_LEN]
            ep.queue(m.MAVLink_serial_control_message(DEV_SHELL, FLAG_REPLY, 0, 0, len(chunk),
                                                      chunk.ljust(DATA_LEN, b"\0")))
            used += FRAME_BYTES
            self.stats["bytes_out"] += len(chunk)
        return used


__all__ = ["ShellServer", "COMMANDS"]
