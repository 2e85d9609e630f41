"""The MAVLink shell client (SERIAL_CONTROL with device SHELL, as QGroundControl's MAVLink console and
PX4's mavlink_shell.py): send a command line, collect the output until the next prompt.

Input goes out with flags RESPOND | EXCLUSIVE in chunks of 70 bytes; the vehicle answers with
SERIAL_CONTROL flagged REPLY. The output of a command is what arrives until the prompt (`nsh> ` or
PX4 SITL's `pxh> `) ends it, without the echo of the line.
"""

from __future__ import annotations

import time

from pymavlink.dialects.v20 import common as mavlink

DEV_SHELL = mavlink.SERIAL_CONTROL_DEV_SHELL
FLAGS = mavlink.SERIAL_CONTROL_FLAG_RESPOND | mavlink.SERIAL_CONTROL_FLAG_EXCLUSIVE
PROMPTS = ("nsh> ", "pxh> ")


class ConsoleTimeout(RuntimeError):
    pass


class ConsoleClient:
    def __init__(self, link):
        self.link = link
        self.sub = link.subscribe(["SERIAL_CONTROL"], link.target)
        self.opened = False

    def _send(self, data: bytes) -> None:
        for i in range(0, max(1, len(data)), 70):  # b"": one empty message
            chunk = data[i:i + 70]
            self.link.send(mavlink.MAVLink_serial_control_message(DEV_SHELL, FLAGS, 0, 0, len(chunk),
                                                                  chunk.ljust(70, b"\0")))

    def _read_until_prompt(self, timeout_s: float) -> str:
        out, end = "", time.monotonic() + timeout_s
        while not out.endswith(PROMPTS):
            msg = self.sub.get(end - time.monotonic())
            if msg is None:
                if time.monotonic() >= end:
                    raise ConsoleTimeout(f"no prompt from the vehicle's shell within {timeout_s:g} s")
                continue
            if msg.device == DEV_SHELL and msg.flags & mavlink.SERIAL_CONTROL_FLAG_REPLY:
                out += bytes(msg.data[:msg.count]).decode("utf-8", "replace")
        return out

    def open(self, timeout_s: float = 5.0) -> str:
        """Wake the shell (a message without input); returns the banner with its prompt."""
        self._send(b"")
        self.opened = True
        return self._read_until_prompt(timeout_s)

    def run(self, line: str, timeout_s: float = 10.0) -> str:
        """One command line -> its output (the echo and the closing prompt removed)."""
        if not self.opened:
            self.open(timeout_s)
        self._send(line.encode() + b"\n")
        out = self._read_until_prompt(timeout_s)
        for p in PROMPTS:
            if out.endswith(p):
                out = out[:-len(p)]
        echo = line + "\n"
        if out.startswith(echo):
            out = out[len(echo):]
        return out.rstrip("\n")

    def close(self) -> None:
        # Without RESPOND the vehicle closes its shell (PX4's behaviour).
        self.link.send(mavlink.MAVLink_serial_control_message(DEV_SHELL, 0, 0, 0, 0, bytes(70)))
        self.sub.close()
