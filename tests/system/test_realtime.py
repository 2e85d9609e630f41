"""Real-time mode: the fcu's monotonic-deadline loop at 250 Hz against a free-running sim."""

import time

from fcuemu.tools.launcher import ProcessGroup
from fcuemu.tools.vehicle_spec import VehicleSpec, start_vehicle


def test_the_realtime_loop_keeps_250_hz_on_the_latest_samples_and_reports_its_jitter():
    group = ProcessGroup()
    try:
        start_vehicle(VehicleSpec(instance="auto", speed=1.0, realtime=True, duration_s=3.0,
                                  api_link=False, gcs_link=False), group)
        group.children["sim"].proc.wait(timeout=60)
    finally:
        group.stop()
        for c in group.children.values():
            c.proc.wait()
    deadline = time.monotonic() + 10
    fcu = group.children["fcu"]
    while fcu.summary is None and time.monotonic() < deadline:
        time.sleep(0.05)  # the reader thread takes the last line
    s = fcu.summary
    assert s is not None, "the fcu printed no summary"
    j = s["period_jitter"]
    # Every period of the fcu's life is accounted for: run on time, or counted as missed.
    periods = j["ticks"] + j["missed_periods"]
    expected = 250 * s["wall_time_s"]
    assert abs(periods - expected) <= 0.02 * expected + 5, (periods, expected)
    assert j["p50_us"] <= j["p99_us"] <= j["max_us"] + 1
    assert j["scheduling"].startswith(("SCHED_FIFO", "SCHED_OTHER"))
    # It flew on the sim's samples: about one per period of the 3 s the sim ran.
    assert 0.8 * 250 * 3.0 <= s["samples"] <= 250 * s["wall_time_s"] + 5
    assert s["tasks"]["attitude"]["runs"] == j["ticks"]
