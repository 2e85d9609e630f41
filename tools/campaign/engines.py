"""Engines: what runs the run attempts. Both use tools.campaign.execute for the attempt itself.

local  (default) this machine, no service: N run processes at a time (N = cores), each forked
       by the engine's zygote; the engine's one loop starts runs, enforces the per-run wall
       timeout, collects results, retries errors, and on Ctrl-C stops every run (SIGTERM, then
       SIGKILL after 1 s) before it returns.
ray    Ray core tasks (`pip install fcuemu[cluster]`), one per run attempt: ray_engine.py.

Retries: an attempt that ends in "error" (its process crashed or was killed, a child died, the
wall timeout, its Ray worker or node lost) is tried again up to `retries` times; pass and fail are
final and never rerun. A retried run's result says so: `attempts` and `previous_errors`.
"""

from __future__ import annotations

import collections
import os
import select
import signal
import time

from . import execute


class Engine:
    name = "?"

    def __init__(self, jobs: int | None, retries: int):
        self.jobs = max(1, int(jobs or os.cpu_count() or 1))
        self.retries = max(0, int(retries))
        self._previous: dict = {}

    def _finish(self, spec: dict, attempt: int, result: dict, steps, pending, on_result, progress) -> None:
        rid = spec["run_id"]
        result["attempts"] = attempt
        result.setdefault("timing", {})["engine"] = self.name
        if result.get("status") == "error" and attempt <= self.retries and not result.get("cancelled"):
            self._previous.setdefault(rid, []).append(result.get("error"))
            pending.appendleft((spec, attempt + 1))
            if progress is not None:
                progress.retry()
            return
        if rid in self._previous:
            result["previous_errors"] = self._previous.pop(rid)
        on_result(result, steps)
        if progress is not None:
            progress.add(result["status"])

    def close(self) -> None:
        pass


class LocalEngine(Engine):
    name = "local"

    def __init__(self, jobs: int | None, retries: int):
        super().__init__(jobs, retries)
        execute.zygote()  # start the run server now (its imports are the engine's start-up)

    def run(self, specs, on_result, progress=None) -> None:
        pending = collections.deque((s, 1) for s in specs)
        inflight: list = []  # (handle, spec, attempt)
        try:
            while pending or inflight:
                while pending and len(inflight) < self.jobs:
                    spec, attempt = pending.popleft()
                    try:
                        h = execute.RunHandle(spec).start()
                    except execute.ZygoteError as e:
                        self._finish(spec, attempt, error_result(spec, f"could not start the run: {e}"), None, pending,
                                     on_result, progress)
                        continue
                    inflight.append((h, spec, attempt))
                if progress is not None:
                    progress.running = len(inflight)
                    progress.draw()
                if not inflight:
                    continue
                wait = max(0.01, min(0.5, min(h.deadline for h, _, _ in inflight) - time.monotonic()))
                zygotes = {h.zygote for h, _, _ in inflight}
                select.select([z.wakeup_fd for z in zygotes], [], [], wait)
                for z in zygotes:
                    z.drain_wakeups()
                for item in list(inflight):
                    h, spec, attempt = item
                    if h.poll():
                        inflight.remove(item)
                        result, steps = h.collect()
                        self._finish(spec, attempt, result, steps, pending, on_result, progress)
        except BaseException:
            cancel_all([h for h, _, _ in inflight])
            raise

    def close(self) -> None:
        execute.shutdown()


def cancel_all(handles) -> None:
    """Stop every run now: SIGTERM, up to KILL_GRACE_S for them to go, then SIGKILL; clean up."""
    for h in handles:
        h.terminate("cancelled")
    deadline = time.monotonic() + execute.KILL_GRACE_S
    for h in handles:
        h.wait(max(0.0, deadline - time.monotonic()))
    for h in handles:
        h.hard_kill()
    for h in handles:
        try:
            h.collect()
        except Exception:  # noqa: BLE001 - cleaning up; nothing to report
            pass
    execute.sweep(os.getpid(), signal.SIGKILL)  # the zygote and any run it still had
    execute.shutdown()


def error_result(spec: dict, why: str) -> dict:
    return {"run_id": spec["run_id"], "index": spec["index"], "campaign": spec.get("campaign", ""),
            "mode": spec["mode"], "varied": spec["varied"], "status": "error", "error": why, "assertions": [],
            "metrics": {}, "refused_commands": [], "timing": {}}
