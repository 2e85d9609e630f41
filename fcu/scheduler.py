"""The firmware scheduler: one table of tasks, run in a fixed order at fixed rates.

Anchor: ArduPilot's scheduler table (task, rate, time budget) and PX4's work
queues. The clock is injected: in lockstep the firmware's time *is* the last
HIL_SENSOR.time_usec and `run(t_us)` is called once per sensor sample; in
real-time mode the fcu process calls it from a monotonic-deadline loop.

A task due at `t_us` runs when `t_us >= next_due`; its next deadline advances
by whole periods in integer microseconds, so a schedule depends only on vehicle
time (deterministic at any speed factor). Each task's execution time is
measured (perf_counter_ns) into min / mean / max, a p99 estimate from a
fixed-size histogram, and an overrun counter against its budget.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

_perf_ns = time.perf_counter_ns

# Execution-time histogram: 1 us buckets up to 2 ms, then one overflow bucket.
_HIST_BUCKETS = 2000


@dataclass(slots=True)
class TaskStats:
    runs: int = 0
    total_ns: int = 0
    min_ns: int = 0
    max_ns: int = 0
    overruns: int = 0
    hist: list = field(default_factory=lambda: [0] * (_HIST_BUCKETS + 1))

    def add(self, ns: int, budget_ns: int) -> None:
        if self.runs == 0 or ns < self.min_ns:
            self.min_ns = ns
        if ns > self.max_ns:
            self.max_ns = ns
        self.runs += 1
        self.total_ns += ns
        if ns > budget_ns:
            self.overruns += 1
        us = ns // 1000
        self.hist[us if us < _HIST_BUCKETS else _HIST_BUCKETS] += 1

    def percentile_us(self, p: float) -> float:
        if self.runs == 0:
            return 0.0
        target = p / 100.0 * self.runs
        seen = 0
        for us, n in enumerate(self.hist):
            seen += n
            if seen >= target:
                return float(us) if us < _HIST_BUCKETS else self.max_ns / 1000.0
        return self.max_ns / 1000.0

    def summary(self) -> dict:
        runs = self.runs or 1
        return {
            "runs": self.runs,
            "min_us": round(self.min_ns / 1000.0, 1),
            "mean_us": round(self.total_ns / runs / 1000.0, 1),
            "p99_us": round(self.percentile_us(99.0), 1),
            "max_us": round(self.max_ns / 1000.0, 1),
            "overruns": self.overruns,
        }


@dataclass(slots=True)
class Task:
    name: str
    rate_hz: float
    budget_us: int
    fn: Callable[[int], None]
    period_us: int = 0
    next_due_us: int = 0
    budget_ns: int = 0
    stats: TaskStats = field(default_factory=TaskStats)


class Scheduler:
    """Runs a fixed-order table of tasks; `run(t_us)` is one scheduler tick."""

    def __init__(self, tick_rate_hz: float = 250.0, profile: bool = True):
        self.tick_rate_hz = tick_rate_hz
        self.tick_period_us = int(round(1e6 / tick_rate_hz))
        self.tasks: list[Task] = []
        self.profile = profile
        self.ticks = 0
        self._started = False

    def add(self, name: str, rate_hz: float, budget_us: int, fn: Callable[[int], None]) -> Task:
        """Append a task; the order of `add` calls is the order of execution."""
        if rate_hz <= 0 or rate_hz > self.tick_rate_hz:
            raise ValueError(f"task {name}: rate {rate_hz} Hz outside (0, {self.tick_rate_hz}] Hz")
        if any(t.name == name for t in self.tasks):
            raise ValueError(f"task {name} added twice")
        period = int(round(1e6 / rate_hz))
        task = Task(name, rate_hz, budget_us, fn, period, 0, budget_us * 1000)
        self.tasks.append(task)
        return task

    def run(self, t_us: int) -> None:
        """Run every task due at vehicle time `t_us`, in table order."""
        if not self._started:
            for task in self.tasks:
                task.next_due_us = t_us
            self._started = True
        self.ticks += 1
        # Half a tick of slack: a 50 Hz task on a 250 Hz clock runs every 5th tick even
        # if the sensor timestamps jitter by a few microseconds.
        horizon = t_us + self.tick_period_us // 2
        profile = self.profile
        for task in self.tasks:
            due = task.next_due_us
            if horizon < due:
                continue
            # Advance by whole periods (skipping missed ones) so the schedule stays on its grid.
            period = task.period_us
            due += period
            while due <= horizon:
                due += period
            task.next_due_us = due
            if profile:
                t0 = _perf_ns()
                task.fn(t_us)
                task.stats.add(_perf_ns() - t0, task.budget_ns)
            else:
                task.fn(t_us)

    # -- snapshots: where the schedule stands (the functions belong to whoever built it) ----
    def timing(self) -> dict:
        return {"started": self._started, "ticks": self.ticks, "due_us": {t.name: t.next_due_us for t in self.tasks}}

    def set_timing(self, timing: dict) -> None:
        """Resume a schedule from `timing()`. A task it does not name (a shell task, when the
        timing came from an in-process run) is due with the soonest task, as a 250 Hz one is."""
        due = timing["due_us"]
        soonest = min(due.values(), default=0)
        for task in self.tasks:
            task.next_due_us = due.get(task.name, soonest)
        self._started = bool(timing["started"])
        self.ticks = int(timing["ticks"])

    def _share_pct(self, task: Task) -> float:
        """Share of the control period `task` uses on average, percent (2 decimals)."""
        per_tick = task.stats.total_ns / 1000.0 / max(self.ticks, 1)
        return round(100.0 * per_tick / self.tick_period_us, 2)

    def load_pct(self) -> float:
        """Share of the control period the whole table uses on average (SYS_STATUS load): the sum of
        `report()`'s period_share_pct, without building the report (its p99 walks every histogram)."""
        return sum(self._share_pct(task) for task in self.tasks)

    def report(self) -> dict:
        """Per-task execution profile, in table order."""
        out = {}
        for task in self.tasks:
            s = task.stats.summary()
            s["rate_hz"] = task.rate_hz
            s["budget_us"] = task.budget_us
            s["period_share_pct"] = self._share_pct(task)
            out[task.name] = s
        return out

    def format_report(self) -> str:
        rows = [f"{'task':<18}{'rate':>7}{'runs':>9}{'min':>8}{'mean':>8}{'p99':>8}{'max':>9}"
                f"{'budget':>8}{'overruns':>10}{'share%':>8}"]
        for name, s in self.report().items():
            rows.append(
                f"{name:<18}{s['rate_hz']:>7g}{s['runs']:>9}{s['min_us']:>8.1f}{s['mean_us']:>8.1f}"
                f"{s['p99_us']:>8.1f}{s['max_us']:>9.1f}{s['budget_us']:>8}{s['overruns']:>10}"
                f"{s['period_share_pct']:>8.2f}"
            )
        return "\n".join(rows)
