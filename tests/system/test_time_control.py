"""Time control: pause a flying vehicle, step exactly N periods, run until a predicate, all deterministic."""

import numpy as np

from fcuemu.iolib.steplog import read
from fcuemu.tools.vehicle import SimVehicle, m


def _fly_to_hover(v):
    v.run_for(1.0)
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_ACCEPTED
    assert v.command(m.MAV_CMD_NAV_TAKEOFF) == m.MAV_RESULT_ACCEPTED


def test_step_run_until_and_identity_with_an_uninterrupted_run(tmp_path):
    with SimVehicle(seed=5, log_dir=str(tmp_path / "a")) as v:
        _fly_to_hover(v)
        t_up = v.run_until(lambda v: v.estimate()["alt_m"] > 1.5, timeout_s=15, chunk_periods=5)
        assert 1.0 < t_up < 6.0
        # Paused while flying: vehicle time does not move.
        t0 = v.request("SYSTEM_TIME").time_boot_ms
        assert v.request("SYSTEM_TIME").time_boot_ms == t0
        assert v.truth()["alt_m"] > 1.0
        v.step(37)  # exactly 37 x 4 ms
        assert v.request("SYSTEM_TIME").time_boot_ms - t0 == 37 * 4
        v.run_to(8_000_000)
        end_a = v.time_us
    with SimVehicle(seed=5, log_dir=str(tmp_path / "b")) as v:
        _fly_to_hover(v)
        v.run_to(8_000_000)
        assert v.time_us == end_a
    for name in ("sim_states.bin", "fcu_steps.bin"):
        a, b = read(str(tmp_path / "a" / name)), read(str(tmp_path / "b" / name))
        assert len(a["t_us"]) == len(b["t_us"]) == 2000
        for col in a:
            assert np.array_equal(a[col], b[col], equal_nan=True), f"{name}:{col}"


def test_set_speed_and_resume_keep_running():
    with SimVehicle(seed=1) as v:
        v.step(10)
        v.set_speed(2.0)
        v.resume()
        t = v.recv("SYSTEM_TIME", 5.0, lambda s: s.time_boot_ms > 400).time_boot_ms
        assert t > 400
        v.pause()
        assert v.time_us >= 400_000
