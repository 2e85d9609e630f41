"""The comparison itself: tolerances, NaN handling, first time out of tolerance, ordering."""

import numpy as np
import pytest

from fcuemu.tools.pil.compare import GROUPS, compare, tolerances
from fcuemu.tools.scenario.runner import RunLog


def _run(n=100, **changes):
    sim = {c: np.zeros(n) for g in GROUPS.values() if g[0] == "sim" for c in g[1]}
    fcu = {c: np.zeros(n) for g in GROUPS.values() if g[0] == "fcu" for c in g[1]}
    sim["t_us"] = fcu["t_us"] = np.arange(n) * 4000.0 + 4000.0
    for key, (start, value) in changes.items():
        part, col = key.split("__")
        (sim if part == "sim" else fcu)[col][start:] = value
    return RunLog(sim, fcu, {})


def test_identical_runs_pass():
    c = compare(_run(), _run())
    assert c.passed and c.samples == 100 and not c.failures()


def test_a_difference_beyond_tolerance_fails_and_names_the_earliest_signal_first():
    mil = _run()
    pil = _run(sim__x=(50, 0.5), fcu__torque_z=(20, 0.2))
    c = compare(mil, pil)
    assert not c.passed
    first = c.failures()[0]
    assert (first.group, first.signal) == ("actuators", "torque_z")
    assert first.first_out_s == pytest.approx(21 * 0.004)
    x = next(s for s in c.signals if s.signal == "x" and s.group == "position")
    assert x.max_abs_error == pytest.approx(0.5) and not x.passed


def test_differences_inside_tolerance_pass_and_relative_tolerance_counts():
    tol = tolerances(None)["position"][0]
    assert compare(_run(), _run(sim__x=(10, 0.5 * tol))).passed
    mil, pil = _run(sim__x=(0, 100.0)), _run(sim__x=(0, 100.5))
    assert not compare(mil, pil).passed
    assert compare(mil, pil, {"position": {"rel": 0.01}}).passed


def test_nan_equals_nan_but_not_a_number():
    assert compare(_run(fcu__sp_x=(0, np.nan)), _run(fcu__sp_x=(0, np.nan))).passed
    assert not compare(_run(fcu__sp_x=(0, np.nan)), _run(fcu__sp_x=(0, 1.0))).passed


def test_length_mismatch_fails_and_unknown_group_is_refused():
    assert "steps" in compare(_run(100), _run(90)).length_mismatch
    with pytest.raises(ValueError, match="unknown signal group"):
        tolerances({"positon": {"abs": 1}})
