"""A plain-terminal progress line: done/total, pass/fail/error counts, rate and time left.

On a terminal it redraws one line (carriage return); elsewhere (CI logs, pipes) it prints a
line at every 10 % and at most every 30 s, so logs stay short.
"""

from __future__ import annotations

import sys
import time


def fmt_duration(s: float) -> str:
    if s != s or s == float("inf"):
        return "--:--"
    s = int(round(s))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m:02d}:{sec:02d}"


class Progress:
    def __init__(self, total: int, already: dict | None = None, stream=None, width: int = 24, label: str = ""):
        self.total = total
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.width = width
        self.label = label
        self.counts = {"pass": 0, "fail": 0, "error": 0}
        for status, n in (already or {}).items():
            self.counts[status] = self.counts.get(status, 0) + n
        self.skipped = sum(self.counts.values())
        self.retries = 0
        self.t0 = time.monotonic()
        self._last_print = 0.0
        self._last_decile = -1
        self._last_line = None
        self.running = 0

    @property
    def done(self) -> int:
        return sum(self.counts.values())

    def add(self, status: str) -> None:
        self.counts[status] = self.counts.get(status, 0) + 1
        self.draw()

    def retry(self) -> None:
        self.retries += 1
        self.draw()

    def eta_s(self) -> float:
        fresh = self.done - self.skipped
        elapsed = time.monotonic() - self.t0
        if fresh <= 0:
            return float("nan")
        return (self.total - self.done) * elapsed / fresh

    def line(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        filled = int(round(frac * self.width))
        bar = "#" * filled + "-" * (self.width - filled)
        c = self.counts
        elapsed = time.monotonic() - self.t0
        fresh = self.done - self.skipped
        rate = f"{fresh / elapsed * 60:.0f}/min" if elapsed > 0 and fresh else "-/min"
        extra = f" retried {self.retries}" if self.retries else ""
        return (f"{self.label}[{bar}] {self.done}/{self.total} {frac * 100:3.0f}%  pass {c['pass']}  "
                f"fail {c['fail']}  error {c['error']}{extra}  running {self.running}  {rate}  "
                f"left {fmt_duration(self.eta_s())}  elapsed {fmt_duration(elapsed)}")

    def draw(self, force: bool = False) -> None:
        now = time.monotonic()
        if self.tty:
            if force or now - self._last_print >= 0.1:
                self.stream.write("\r" + self.line() + "\x1b[K")
                self.stream.flush()
                self._last_print = now
            return
        decile = int(10 * self.done / self.total) if self.total else 10
        line = self.line()
        if force and line.split("  running")[0] == (self._last_line or "").split("  running")[0]:
            return
        if force or decile != self._last_decile or now - self._last_print >= 30.0:
            self._last_line = line
            self.stream.write(line + "\n")
            self.stream.flush()
            self._last_print = now
            self._last_decile = decile

    def close(self) -> None:
        self.draw(force=True)
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
