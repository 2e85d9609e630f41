"""Lockstep determinism: a run is a function of its inputs and seed, at any speed and over either link."""

import numpy as np
import pytest

from fcuemu.tools.scenario import load
from fcuemu.tools.scenario.drivers import MilDriver, PilDriver
from fcuemu.tools.scenario.runner import ScenarioRunner


def _short_hover(seed=7, duration_s=6.0):
    return load("hover", seed=seed, duration_s=duration_s)


def _pil(sc, **kw):
    d = PilDriver(sc, **kw)
    try:
        return ScenarioRunner(sc, d).run()
    finally:
        d.stop()


def assert_identical(a, b):
    for part in ("sim", "fcu"):
        x, y = getattr(a, part), getattr(b, part)
        assert len(x["t_us"]) == len(y["t_us"]) > 100
        for col in x:
            assert np.array_equal(x[col], y[col], equal_nan=True), f"{part}.{col} differs"


def test_same_seed_gives_identical_logs_and_another_seed_does_not():
    a = _pil(_short_hover(seed=7))
    b = _pil(_short_hover(seed=7))
    assert_identical(a, b)
    c = _pil(_short_hover(seed=8))
    assert not np.array_equal(a.sim["z"], c.sim["z"])


def test_speed_0_equals_speed_1():
    sc = _short_hover(duration_s=3.0)
    assert_identical(_pil(sc, speed=0.0), _pil(sc, speed=1.0))


def test_serial_link_equals_udp_link():
    """As fast as it goes (the sim's pseudo-terminal, no pump) and paced (through the vserial pump)."""
    sc = _short_hover(duration_s=4.0)
    udp = _pil(sc, link="udp")
    assert_identical(udp, _pil(sc, link="serial"))
    paced = _short_hover(duration_s=2.0)
    assert_identical(_pil(paced, link="udp"), _pil(paced, link="serial", speed=1.0))


def test_a_lockstep_serial_link_joins_sim_and_fcu_directly(vehicle_factory):
    """Speed 0: the sim offers a pseudo-terminal, the fcu opens it as its serial port, nothing between."""
    v = vehicle_factory(link="serial", speed=0.0)
    device = v.sim_ready["device"]
    assert device.startswith("/dev/") and v.sim_ready["hil"] == f"pty:{device}"
    assert "vserial" not in v.group.children
    assert v.fcu_ready["hil"].startswith(f"serial:{device}:")


def test_mil_equals_pil_bit_for_bit():
    """The firmware in-process and as a process over MAVLink fly exactly the same (PIL's strongest form)."""
    sc = _short_hover(duration_s=5.0)
    mil = ScenarioRunner(sc, MilDriver(sc)).run()
    assert_identical(mil, _pil(sc))


def test_a_stalled_fcu_and_re_sent_cycles_do_not_change_the_flight():
    """An overloaded machine: the fcu freezes for longer than the sim's re-send interval,
    so the sim re-offers whole cycles (GPS, battery, sensor); the flight must not change."""
    import os
    import signal
    import threading
    import time

    sc = _short_hover(duration_s=8.0)
    calm = _pil(sc)
    d = PilDriver(sc)
    fcu_pid = d.v.group.children["fcu"].pid
    stop = threading.Event()

    def stall():
        try:
            while not stop.is_set():
                os.kill(fcu_pid, signal.SIGSTOP)
                time.sleep(0.12)  # > RESEND_S (0.1 s): the sim re-sends the cycle
                os.kill(fcu_pid, signal.SIGCONT)
                time.sleep(0.03)
        except ProcessLookupError:  # the run ended and the vehicle was stopped
            pass

    t = threading.Thread(target=stall, daemon=True)
    t.start()
    try:
        stormy = ScenarioRunner(sc, d).run()
    finally:
        stop.set()
        t.join()
        try:
            os.kill(fcu_pid, signal.SIGCONT)
        except ProcessLookupError:
            pass
        d.stop()
    resends = (d.summaries().get("sim") or {}).get("resends", 0)
    assert resends > 3, f"the stalls caused only {resends} re-sends"
    assert_identical(calm, stormy)
