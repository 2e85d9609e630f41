"""The estimator as the firmware uses it: convergence, health reasons, failures, reset, determinism."""

import dataclasses
import math

import pytest

from fcuemu.fcu.estimator import Estimator, EstimatorConfig
from fcuemu.fcu.topics import RESET_BIT

from .est_synth import FIELD_NED, Sensors, Synth, Trajectory, tilt_err_deg
from .test_est_position import flight, sensors

D = math.radians


def config(**kw):
    kw.setdefault("mag_decl_rad", math.atan2(FIELD_NED[1], FIELD_NED[0]))
    return dataclasses.replace(EstimatorConfig.default(), **kw)


def first_converged_s(est, synth, seconds):
    """Vehicle time of the first converged status (read every sample), or None."""
    for _ in range(int(seconds * 250)):
        sample, gps, _ = synth.sample()
        if gps is not None:
            est.update_gps(gps)
        est.update_imu(sample)
        if est.status.converged:
            return sample.time_us * 1e-6
    return None


def test_no_data_yet():
    st = Estimator().status
    assert not st.converged and not st.attitude_ok and st.reason == "estimator: no IMU data"


@pytest.mark.parametrize("gps_every", [25, 50])  # 10 Hz and 5 Hz GPS
def test_converged_on_the_ground_within_one_second(gps_every):
    sens = Sensors(seed=20, gps_every=gps_every, mag_every=3, baro_every=5, gyro_bias=(0.002, -0.002, 0.001))
    synth = Synth(Trajectory.static(D(2), D(-3), D(75)), sens)
    est = Estimator(config())
    t = first_converged_s(est, synth, 2.0)
    assert t is not None and t <= 1.0, t
    # and it stays so, with nothing to complain about
    for tr, e in synth.run(est, 5.0):
        assert e.attitude_valid and e.local_valid and e.global_valid
    st = est.status
    assert st.converged and st.reason == "" and st.reasons == ()
    assert st.gps_ok and st.mag_ok and st.baro_ok and st.heading_ok and not st.dead_reckoning
    e = est.estimate
    assert tilt_err_deg(e, tr) < 0.3
    assert math.hypot(*e.pos_ned_m[:2]) < 0.5 and abs(e.pos_ned_m[2]) < 0.5
    assert math.hypot(*e.vel_ned_m_s) < 0.1
    assert e.ref_alt_amsl_m == pytest.approx(synth.s.alt0, abs=1.0)
    assert e.ref_lat_deg == pytest.approx(synth.s.lat0, abs=1e-5)


def test_reasons_while_starting():
    synth = Synth(Trajectory.static(), Sensors(seed=21))
    est = Estimator(config())
    synth.run(est, 0.1)
    st = est.status
    assert not st.converged and not st.attitude_ok
    assert st.reason.startswith("estimator: aligning attitude")
    assert any("EKF2_REQ_GPS_H" in r for r in st.reasons)


def test_slow_start_parameter_holds_position_invalid():
    synth = Synth(Trajectory.static(), Sensors(seed=22))
    est = Estimator(config(req_gps_good_s=3.0))
    out = synth.run(est, 2.9)
    assert not any(e.local_valid or e.global_valid for _, e in out)
    assert est.status.reason.startswith("estimator: GPS checks passing for 2.") and not est.status.converged
    t = first_converged_s(est, synth, 1.0)
    assert t is not None and 3.0 <= t <= 3.11


@pytest.mark.parametrize("field,value,reason", [
    ("eph_m", 4.1, "estimator: GPS horizontal accuracy 4.1 m > 3.0 m"),
    ("epv_m", 7.5, "estimator: GPS vertical accuracy 7.5 m > 5.0 m"),
    ("satellites", 4, "estimator: GPS satellites 4 < 6"),
    ("fix_type", 2, "estimator: no 3D GPS fix (fix type 2)"),
])
def test_bad_gps_blocks_convergence_with_a_reason(field, value, reason):
    synth = Synth(Trajectory.static(), dataclasses.replace(Sensors(seed=23), **{field: value}))
    est = Estimator(config())
    out = synth.run(est, 3.0)
    assert not any(e.local_valid for _, e in out)
    st = est.status
    assert not st.converged and st.reason == reason


def test_gps_check_bits_select_the_checks():
    synth = Synth(Trajectory.static(), Sensors(seed=24, eph_m=4.1, satellites=4))
    est = Estimator(config(gps_check=0))  # no quality checks, a 3D fix is still required
    assert first_converged_s(est, synth, 1.5) is not None


@pytest.mark.parametrize("how", ["silence", "fix_lost"])
def test_gps_loss_invalidates_position_with_a_reason(how):
    synth = Synth(flight(), sensors(seed=25))
    est = Estimator(config())
    synth.run(est, 10.0)
    assert est.status.converged
    if how == "silence":
        synth.gps_enabled = False
    else:
        synth.s.fix_type = 2
    synth.run(est, 0.3)
    st = est.status
    assert st.local_position_ok and st.converged  # one or two missing fixes: nothing to report yet
    synth.run(est, 0.4)
    st = est.status
    assert st.local_position_ok and st.dead_reckoning and not st.converged and not st.gps_ok
    assert "GPS lost for 0." in st.reason and st.reason.endswith(", dead reckoning")
    if how == "fix_lost":
        assert "(no 3D GPS fix (fix type 2))" in st.reason
    synth.run(est, 0.5)
    st = est.status
    assert not st.local_position_ok and not st.global_position_ok and not est.estimate.local_valid
    assert st.reason.endswith(", position invalid")
    assert st.attitude_ok  # attitude does not need GPS


@pytest.mark.parametrize("sensor,word", [("mag", "magnetometer"), ("baro", "barometer")])
def test_stale_mag_or_baro_is_reported(sensor, word):
    synth = Synth(Trajectory.static(), Sensors(seed=26))
    est = Estimator(config())
    synth.run(est, 2.0)
    assert est.status.converged
    setattr(synth, sensor + "_enabled", False)
    synth.run(est, 0.4)
    assert est.status.converged
    synth.run(est, 0.3)
    st = est.status
    assert not st.converged and st.reason == f"estimator: {word} stale (no data for 0.7 s)"
    assert st.local_position_ok  # GPS still aids the position
    assert st.heading_ok == (sensor != "mag") and st.mag_ok == (sensor != "mag")
    assert st.baro_ok == (sensor != "baro")
    setattr(synth, sensor + "_enabled", True)
    synth.run(est, 0.1)
    assert est.status.converged


def test_reset_bit_reinitialises():
    synth = Synth(Trajectory.static(D(10), 0.0, 0.0), Sensors(seed=27))
    est = Estimator(config())
    synth.run(est, 3.0)
    assert est.status.converged and est.resets == 0
    synth.traj = Trajectory.static(D(-25), D(15), D(90))  # the sim restarted somewhere else
    synth.extra_bits = RESET_BIT
    tr, e = synth.run(est, 0.004)[0]
    synth.extra_bits = 0
    assert est.resets == 1
    assert tilt_err_deg(e, tr) < 1.0  # fast start from the new sample, no memory of the old
    assert not e.attitude_valid and not e.local_valid
    assert est.status.reason.startswith("estimator: aligning attitude")
    assert first_converged_s(est, synth, 1.5) is not None


def test_time_going_backwards_reinitialises():
    synth = Synth(Trajectory.static(), Sensors(seed=28))
    est = Estimator(config())
    synth.run(est, 1.0)
    synth.k = 0
    synth.run(est, 0.1)
    assert est.resets == 1 and not est.estimate.attitude_valid


def test_deterministic():
    def run():
        synth = Synth(flight(), sensors(seed=29))
        est = Estimator(config())
        out = [e for _, e in synth.run(est, 15.0)]
        return out, est.status

    a, sa = run()
    b, sb = run()
    assert a == b and sa == sb  # dataclass equality: every float bit-identical
    assert repr(a[-1]) == repr(b[-1])


def test_corrupt_samples_are_skipped():
    nan = float("nan")
    synth = Synth(flight(), sensors(seed=30))
    est = Estimator(config())
    synth.run(est, 5.0)
    for field in ("gyro_frd_rad_s", "accel_frd_m_s2", "mag_frd_gauss"):
        sample, gps, _ = synth.sample()
        sample = dataclasses.replace(sample, **{field: (nan, 0.0, float("inf"))}, baro_alt_m=nan)
        if gps is not None:
            gps = dataclasses.replace(gps, lat_deg=nan, eph_m=nan)
            est.update_gps(gps)
        est.update_imu(sample)
    assert est.bad_imu_samples == 2
    out = synth.run(est, 2.0)
    e = out[-1][1]
    values = [*e.q_wxyz, *e.pos_ned_m, *e.vel_ned_m_s, *e.rates_frd_rad_s, e.eph_m, e.epv_m]
    assert all(math.isfinite(v) for v in values)
    assert est.status.converged and tilt_err_deg(e, out[-1][0]) < 1.0


def test_set_config_retunes_without_a_reset():
    synth = Synth(Trajectory.static(0.0, 0.0, D(40)), Sensors(seed=31, gps_every=25))
    est = Estimator(config())
    synth.run(est, 3.0)
    before = est.estimate
    est.set_config(config(mag_decl_rad=D(20.0), noaid_timeout_s=3.0))
    assert est.resets == 0 and est.estimate is before
    out = synth.run(est, 20.0)
    # the heading walks to the new declination (true heading + 20 deg - field's 4 deg)
    assert math.degrees(out[-1][1].yaw_rad) > 40.0 + 10.0
    synth.gps_enabled = False
    dark = synth.run(est, 4.0)
    assert 2.85 <= sum(e.local_valid for _, e in dark) * 0.004 <= 3.0  # the new EKF2_NOAID_TOUT
