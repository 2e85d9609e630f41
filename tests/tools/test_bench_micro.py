"""The micro-benchmarks run (their numbers are `fcuemu bench`'s business, not a test's)."""

from fcuemu.tools.bench import control, estimator


def test_control_bench_runs():
    res = control.run(n=200, mode=0)
    assert set(res) >= {"position", "mixer", "chain.step"} and all(v > 0 for v in res.values())


def test_estimator_bench_runs(capsys):
    assert estimator.main(["--seconds", "3", "--repeat", "1"]) == 0
    assert "us per update_imu" in capsys.readouterr().out


def test_reference_loop_is_a_positive_time():
    from fcuemu.tools.bench import users

    assert 0.0 < users.reference_loop_ms(20_000) < 10_000.0


def test_sitl_bench_runs_what_users_run_with_both_links_heard():
    """`fcuemu sitl --speed 0` as launched by a user: it exits 0 and a client on each link hears it."""
    from fcuemu.tools.bench import users

    r = users.sitl_rtf(16.0, "udp")  # the hover scenario judges from 15 s on
    assert r["rtf"] > 0 and r["wall_s"] > r["inside_wall_s"] > 0
    assert r["api_packets"] > 300  # 16 vehicle s of the API link's streams
    assert r["gcs_packets"] == -1 or r["gcs_packets"] > 5  # -1: another vehicle's ground station had 14550


def test_bench_writes_its_table_with_the_reference_loop(tmp_path):
    from fcuemu.tools.cli import main

    out = tmp_path / "B.md"
    assert main(["bench", "--only", "procstart", "--runs", "1", "--out", str(out)]) == 0
    text = out.read_text()
    assert "| measurement | median | min .. max | goal | reference loop ms | load after |" in text
    row = next(line for line in text.splitlines() if line.startswith("| fcu_process_start_s |"))
    assert float(row.split("|")[5]) > 0  # the reference loop timed before the run
