"""SpinGovernor: a lockstep process busy-waits only while it does not wait for a CPU itself."""

import os
import subprocess
import sys
import time

import pytest

from fcuemu.iolib import spin
from fcuemu.iolib.spin import SpinGovernor

pytestmark = pytest.mark.skipif(not os.path.exists("/proc/self/schedstat"), reason="needs Linux schedstat")


def _busy_for(seconds: float) -> None:
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        pass


def test_a_process_alone_on_its_core_may_spin():
    gov = SpinGovernor(0.001)
    assert gov.check(time.perf_counter()) == 0.001
    for _ in range(3):
        time.sleep(spin.WINDOW_S)  # idle: never waiting for a CPU
        assert gov.check(time.perf_counter()) == 0.001
    assert gov.backoffs == 0


def test_a_process_that_waits_for_its_core_backs_off_and_comes_back_later():
    cpu = sorted(os.sched_getaffinity(0))[0]
    before = os.sched_getaffinity(0)
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True) for _ in range(2)]
    try:
        for h in hogs:
            os.sched_setaffinity(h.pid, {cpu})
        os.sched_setaffinity(0, {cpu})  # three runnable processes on one core: we wait 2/3 of the time
        gov = SpinGovernor(0.001)
        gov.check(time.perf_counter())
        for _ in range(3):
            _busy_for(spin.WINDOW_S)
            gov.check(time.perf_counter())
        assert gov.check(time.perf_counter()) == 0.0
        assert gov.backoffs == 1
    finally:
        os.sched_setaffinity(0, before)
        for h in hogs:
            h.kill()
            h.wait()
    t_off = time.perf_counter()
    while time.perf_counter() - t_off < spin.BACKOFF_S + 2 * spin.WINDOW_S:
        time.sleep(spin.WINDOW_S)
        gov.check(time.perf_counter())
    # The machine is free again, as far as this process can tell: on a machine other work loads,
    # a window can still show waiting after the hogs are gone, so wait for one that does not.
    deadline = time.perf_counter() + 30.0
    while gov.check(time.perf_counter()) != 0.001 and time.perf_counter() < deadline:
        time.sleep(spin.WINDOW_S)
    assert gov.check(time.perf_counter()) == 0.001
