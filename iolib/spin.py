"""When a lockstep process may busy-wait for its peer instead of blocking.

Busy-waiting (`_Udp.spin_readable`) spares the peer's datagram a wake-up, the dearest part of a
cycle on this kind of machine: one vehicle runs about twice as fast. But with more runnable
processes than cores it takes the CPU the others need (two vehicles on two cores: ~20 % less in
total). So a process spins only while it hardly waits for a CPU itself, by the scheduler's own
account (/proc/self/schedstat: time spent runnable but not running), and backs off for a while
when it does.
"""

from __future__ import annotations

WINDOW_S = 0.25  # how often the account is read
MAX_WAIT_SHARE = 0.1  # runnable-but-waiting share of a window above which spinning stops ...
BACKOFF_S = 2.0  # ... for this long


def _runqueue_wait_ns() -> int | None:
    try:
        with open("/proc/self/schedstat", "rb") as f:
            return int(f.read().split()[1])
    except (OSError, IndexError, ValueError):
        return None


class SpinGovernor:
    def __init__(self, spin_s: float):
        self.spin_s = spin_s
        self.active_s = spin_s if _runqueue_wait_ns() is not None else 0.0  # no account: never spin
        self._enabled = self.active_s > 0
        self._next = 0.0
        self._last = None  # (wait ns, time s)
        self._off_until = 0.0
        self.backoffs = 0

    def check(self, now_s: float) -> float:
        """The spin to use now (seconds; 0 = block at once). Cheap between windows."""
        if now_s < self._next or not self._enabled:
            return self.active_s
        self._next = now_s + WINDOW_S
        wait_ns = _runqueue_wait_ns()
        if wait_ns is None:
            self._enabled, self.active_s = False, 0.0
            return 0.0
        if self._last is not None:
            dt = now_s - self._last[1]
            share = (wait_ns - self._last[0]) / (dt * 1e9) if dt > 0 else 0.0
            if share > MAX_WAIT_SHARE:
                if self.active_s:
                    self.backoffs += 1
                self.active_s, self._off_until = 0.0, now_s + BACKOFF_S
            elif now_s >= self._off_until:
                self.active_s = self.spin_s
        self._last = (wait_ns, now_s)
        return self.active_s
