"""`gcs shell` driven through a pseudo-terminal, as a person would: type, Tab, read the screen."""

from __future__ import annotations

import fcntl
import os
import re
import select
import struct
import subprocess
import sys
import termios
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class Pty:
    """A child process on a pty; `expect` reads until a pattern shows up (or fails after a timeout)."""

    def __init__(self, argv, env, rows=30, cols=120):
        self.master, slave = os.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, cols, 0, 0))
        self.proc = subprocess.Popen(argv, stdin=slave, stdout=slave, stderr=slave, env=env, cwd=ROOT,
                                     start_new_session=True, close_fds=True)
        os.close(slave)
        self.buf = b""
        self.mark = 0

    def send(self, text: str) -> None:
        os.write(self.master, text.encode())

    def _fill(self, timeout: float) -> bool:
        r, _, _ = select.select([self.master], [], [], timeout)
        if not r:
            return True
        try:
            data = os.read(self.master, 65536)
        except OSError:  # EIO: the child closed the terminal
            return False
        self.buf += data
        return bool(data)

    def expect(self, pattern: bytes, timeout: float = 15.0) -> re.Match:
        """Wait for `pattern` in the output after the last match."""
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout
        while True:
            m = rx.search(self.buf, self.mark)
            if m:
                self.mark = m.end()
                return m
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not self._fill(min(remaining, 0.5)) and self.proc.poll() is not None:
                tail = self.buf[-3000:].decode("utf-8", "replace")
                raise AssertionError(f"{pattern!r} not seen within {timeout} s; screen tail:\n{tail}")

    def close(self) -> int | None:
        try:
            return self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            return None
        finally:
            os.close(self.master)


def test_gcs_shell_through_a_pty(vehicle_factory, tmp_path):
    v = vehicle_factory(speed=3.0)
    env = dict(os.environ, TERM="xterm", GCS_LOG_DIR=str(tmp_path / "logs"), GCS_HISTORY=str(tmp_path / "history"))
    env.pop("GCS_CONNECT", None)
    t = Pty([sys.executable, "-m", "fcuemu.groundstation", "--connect", f"udpout:127.0.0.1:{v.link_port('extra0')}",
             "shell"], env)
    try:
        t.expect(rb"gcs shell: vehicle %d" % v.sysid)
        t.expect(rb"gcs %d AUTO\.LOITER disarmed> " % v.sysid)
        # The status line: top row, reverse video, redrawn in place (save cursor, row 1, restore).
        t.expect(rb"\x1b7\x1b\[1;1H\x1b\[2K\x1b\[7msys %d \| AUTO\.LOITER \| disarmed" % v.sysid)

        # Tab completion: command, then a flight mode.
        t.send("mo\t")
        t.expect(rb"mode ")
        t.send("AUTO.LO\t")
        t.expect(rb"AUTO\.LOITER ")
        t.send("\r")
        t.expect(rb"\r\nmode AUTO\.LOITER\r\n")
        t.expect(rb"disarmed> ")

        t.send("status\r")
        t.expect(rb"Battery .*\d+%")
        t.expect(rb"disarmed> ")

        # A refused command: the vehicle's result and reason, and the exit code, then the prompt again.
        t.send("mode AUTO.MISSION\r")
        t.expect(rb"TEMPORARILY_REJECTED.*no mission")
        t.expect(rb"\[exit 1\]")
        t.expect(rb"disarmed> ")

        # A long transfer shows progress; afterwards parameter names complete.
        t.send("param list MIS_\r")
        t.expect(rb"parameters \[#+ *\] (\d+)/\1")
        t.expect(rb"MIS_TAKEOFF_ALT +\d")
        t.expect(rb"disarmed> ")
        t.send("param get MIS_TAK\t")
        t.expect(rb"MIS_TAKEOFF_ALT ")
        t.send("\r")
        t.expect(rb"MIS_TAKEOFF_ALT = [0-9.]+\r\n")

        # Arm: the command answers, and the live status line follows the vehicle by itself.
        t.send("arm\r")
        t.expect(rb"\r\narmed\r\n")
        t.expect(rb"ARMED> ")
        t.expect(rb"\x1b\[7msys %d \| AUTO\.LOITER \| ARMED" % v.sysid, timeout=10)
        t.send("disarm\r")
        t.expect(rb"\r\ndisarmed\r\n")
        # --json works in the shell too.
        t.send("mission status --json\r")
        t.expect(rb'\{"ok": true, "command": "mission status"')
        t.send("quit\r")
        rc = t.close()
    finally:
        if t.proc.poll() is None:
            t.proc.kill()
    assert rc == 0
    history = (tmp_path / "history").read_text()
    assert "param get MIS_TAKEOFF_ALT" in history and "status" in history
