"""The task table: fixed order, rates on a vehicle-time grid, execution statistics and overruns."""

import time

import pytest

from fcuemu.fcu.scheduler import Scheduler


def test_tasks_run_in_table_order_at_their_rates():
    s = Scheduler(250.0)
    calls = []
    s.add("fast", 250, 100, lambda t: calls.append(("fast", t)))
    s.add("slow", 50, 100, lambda t: calls.append(("slow", t)))
    s.add("slower", 10, 100, lambda t: calls.append(("slower", t)))
    for k in range(250):
        s.run(k * 4000)
    names = [c[0] for c in calls]
    assert names.count("fast") == 250 and names.count("slow") == 50 and names.count("slower") == 10
    # Within a tick the order is the table's.
    first_tick = [c[0] for c in calls if c[1] == 0]
    assert first_tick == ["fast", "slow", "slower"]
    slow_times = [c[1] for c in calls if c[0] == "slow"]
    assert slow_times[:3] == [0, 20000, 40000]


def test_small_timestamp_jitter_does_not_shift_the_grid_and_gaps_skip_whole_periods():
    s = Scheduler(250.0)
    runs = []
    s.add("slow", 50, 100, runs.append)
    for k in range(50):
        s.run(k * 4000 + (3 if k % 2 else -3))  # +-3 us jitter on the sensor clock
    assert len(runs) == 10
    s2 = Scheduler(250.0)
    r2 = []
    s2.add("slow", 50, 100, r2.append)
    for t in (0, 4000, 100000, 104000, 120000):  # a gap: missed periods are skipped, not replayed
        s2.run(t)
    assert r2 == [0, 100000, 120000]


def test_statistics_and_overruns_against_the_budget():
    s = Scheduler(250.0)
    s.add("quick", 250, 1000, lambda t: None)
    s.add("slow", 250, 50, lambda t: time.sleep(0.0002))
    for k in range(20):
        s.run(k * 4000)
    rep = s.report()
    assert rep["quick"]["runs"] == 20 and rep["quick"]["overruns"] == 0
    assert rep["slow"]["overruns"] == 20 and rep["slow"]["min_us"] >= 150
    assert rep["slow"]["p99_us"] <= rep["slow"]["max_us"]
    assert 0 < rep["slow"]["period_share_pct"] < 100
    assert "slow" in s.format_report()


def test_bad_tables_are_refused():
    s = Scheduler(250.0)
    s.add("a", 250, 10, lambda t: None)
    with pytest.raises(ValueError):
        s.add("a", 50, 10, lambda t: None)
    with pytest.raises(ValueError):
        s.add("b", 500, 10, lambda t: None)
