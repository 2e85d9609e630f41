"""Logs that cannot be written (a full disk: /dev/full answers every write with ENOSPC) stop cleanly:
the error is said once, the program goes on, and telling someone (who may log again) cannot deadlock."""

import os

import pytest

from fcuemu.iolib.steplog import StepLog, read
from fcuemu.iolib.tlog import TlogWriter

pytestmark = pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")


def test_a_tlog_on_a_full_disk_stops_once_and_its_error_handler_may_log_again():
    told = []
    w = None

    def on_error(text):
        told.append(text)
        w.write(b"\xfd" * 20)  # e.g. a STATUSTEXT about it, which the same log would take

    w = TlogWriter("/dev/full", clock_us=lambda: 1, on_error=on_error)
    for _ in range(10_000):  # more than its 64 KiB buffer
        w.write(b"\xfd" * 60)
    w.close()
    assert len(told) == 1 and "No space left on device" in told[0] and w.error == told[0]


def test_a_step_log_that_fails_stops_and_keeps_its_whole_rows(tmp_path):
    path = tmp_path / "steps.bin"
    told = []
    log = StepLog(str(path), ["t_us", "x"], flush_rows=10, on_error=told.append)
    assert read(str(path)).columns == ["t_us", "x"]  # the header is on disk at once
    for i in range(25):
        log.write((i, 2.0 * i))
    log._f.close()  # the file goes away under the log (as a disk that fails would take it)
    log._f = open("/dev/full", "wb")
    for i in range(25, 50):
        log.write((i, 2.0 * i))
    log.close()
    assert len(told) == 1 and log.error
    data = read(str(path))
    assert list(data["t_us"]) == list(range(20))  # two flushes of 10 whole rows; nothing after the failure


def test_a_step_log_cannot_start_on_a_full_disk():
    with pytest.raises(OSError):
        StepLog("/dev/full", ["t_us"])
