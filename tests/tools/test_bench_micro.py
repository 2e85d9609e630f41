"""The micro-benchmarks run (their numbers are `fcuemu bench`'s business, not a test's)."""

from fcuemu.tools.bench import control, estimator


def test_control_bench_runs():
    res = control.run(n=200, mode=0)
    assert set(res) >= {"position", "mixer", "chain.step"} and all(v > 0 for v in res.values())


def test_estimator_bench_runs(capsys):
    assert estimator.main(["--seconds", "3", "--repeat", "1"]) == 0
    assert "us per update_imu" in capsys.readouterr().out
