"""The receiver thread: blocked in select() on the link's file descriptor and a wake-up pipe.

It wakes when bytes arrive (handed to `on_data`), when a timer is due (`due(now)` says when
the next one is, `on_due(now)` runs what is due) or when woken (`wake()`, after a timer
changed). Nothing polls: an idle link costs what the vehicle's telemetry rate costs. A
transport that fails (a broken socket, an unplugged serial adapter) is reported once to
`on_error`, and the thread ends.
"""

from __future__ import annotations

import os
import select
import threading
import time


class Receiver:
    def __init__(self, transport, *, on_data, due, on_due, on_error, name: str = "gcs-link"):
        self.transport = transport
        self._on_data = on_data
        self._due = due
        self._on_due = on_due
        self._on_error = on_error
        self.stopping = False
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_r, False)
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def wake(self) -> None:
        """Make the thread re-plan its timers now (e.g. after a period changed)."""
        try:
            os.write(self._wake_w, b"x")
        except OSError:
            pass

    def stop(self) -> None:
        """End the thread (waiting up to 2 s for it); `close()` then releases the pipe."""
        self.stopping = True
        self.wake()
        self._thread.join(timeout=2.0)

    def close(self) -> None:
        os.close(self._wake_r)
        os.close(self._wake_w)

    def _run(self) -> None:
        while not self.stopping:
            now = time.monotonic()
            due = self._due(now)
            try:
                fd = self.transport.fileno()
                ready, _, _ = select.select([self._wake_r, fd], [], [], max(0.0, due - now))
            except (OSError, ValueError) as e:
                if self.stopping:
                    return
                self._on_error(f"link error: {e}")
                return
            if self.stopping:
                return
            if self._wake_r in ready:
                try:
                    os.read(self._wake_r, 4096)
                except OSError:
                    pass
            if fd in ready:
                try:
                    data = self.transport.recv()
                    if data:
                        self._on_data(data)
                except Exception as e:  # a broken socket / unplugged serial adapter
                    if self.stopping:
                        return
                    self._on_error(f"link error: {e}")
                    return
            self._on_due(time.monotonic())
