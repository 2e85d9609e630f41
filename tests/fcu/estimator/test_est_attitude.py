"""Attitude filter: fast start, convergence, gyro bias, heading from the magnetometer, accel gating."""

import dataclasses
import math

import pytest

from fcuemu.fcu.estimator import Estimator, EstimatorConfig

from .est_synth import FIELD_NED, Sensors, Signal, Synth, Trajectory, angle_err_deg, tilt_err_deg

D = math.radians


def errors(e, tr):
    return tilt_err_deg(e, tr), angle_err_deg(e.yaw_rad, tr["euler"][2])


def decl_of(field):
    return math.atan2(field[1], field[0])


def config(**kw):
    return dataclasses.replace(EstimatorConfig.default(), **kw)


def test_tilted_yawed_static_start_converges_within_half_a_second():
    traj = Trajectory.static(D(20), D(-10), D(120))
    sens = Sensors(seed=1, gyro_bias=(0.01, -0.008, 0.006))
    est = Estimator(config(mag_decl_rad=decl_of(FIELD_NED)))
    out = Synth(traj, sens).run(est, 1.0)
    t_valid = next(e.time_us for _, e in out if e.attitude_valid)
    assert t_valid <= 500_000
    for tr, e in out:
        if e.time_us >= 500_000:
            tilt, yaw = errors(e, tr)
            assert tilt < 0.5 and yaw < 1.0, (e.time_us, tilt, yaw)
    st = est.status
    assert st.attitude_ok and st.heading_ok


def test_converges_from_a_bad_first_sample():
    """A bump on the first sample (8 deg tilt, 20 deg heading): alignment removes it within 1 s."""
    traj = Trajectory.static(D(5), D(3), D(-60))
    synth = Synth(traj, Sensors(seed=2))
    est = Estimator(config(mag_decl_rad=decl_of(FIELD_NED)))
    sample, gps, tr = synth.sample()
    c, s = math.cos(D(8)), math.sin(D(8))
    ax, ay, az = sample.accel_frd_m_s2
    mx, my, mz = sample.mag_frd_gauss
    c2, s2 = math.cos(D(20)), math.sin(D(20))
    sample = dataclasses.replace(sample, accel_frd_m_s2=(ax, c * ay - s * az, s * ay + c * az),  # about body x
                                 mag_frd_gauss=(c2 * mx - s2 * my, s2 * mx + c2 * my, mz))     # about body z
    e0 = est.update_imu(sample)
    assert errors(e0, tr)[0] > 7.0 and errors(e0, tr)[1] > 15.0
    tr, e = synth.run(est, 1.0)[-1]
    tilt, yaw = errors(e, tr)
    assert tilt < 0.5 and yaw < 1.0


def test_static_gyro_bias_is_learnt_during_alignment():
    bias = (0.03, -0.02, 0.015)
    est = Estimator()
    Synth(Trajectory.static(D(3), D(-4), D(30)), Sensors(seed=3, gyro_bias=bias)).run(est, 0.6)
    b = est.status.gyro_bias_frd_rad_s
    assert all(abs(b[i] - bias[i]) < 0.001 for i in range(3)), b


def test_gyro_bias_change_in_flight_is_learnt():
    """The bias jumps after alignment (temperature, say): the complementary filter learns it."""
    traj = Trajectory(roll=Signal(0.0, 0.0, (D(4), 0.7, 0.0)), pitch=Signal(0.0, 0.0, (D(3), 0.5, 1.0)),
                      yaw=Signal(0.0, 0.0, (D(30), 0.05, 0.0)))
    sens = Sensors(seed=4)
    synth = Synth(traj, sens)
    est = Estimator(config(mag_decl_rad=decl_of(FIELD_NED)))
    synth.run(est, 1.0)
    bias = (0.008, -0.006, 0.01)
    sens.gyro_bias = bias
    worst = 0.0
    for tr, e in synth.run(est, 59.0):
        worst = max(worst, errors(e, tr)[0])
    b = est.status.gyro_bias_frd_rad_s
    assert all(abs(b[i] - bias[i]) < 0.002 for i in range(3)), b
    # the tilt error peaks near |bias| / ATT_W_ACC (2.9 deg), then shrinks as the bias is learnt
    assert worst < 1.1 * math.degrees(math.hypot(bias[0], bias[1]) / est.config.w_acc)
    tilt, yaw = errors(e, tr)
    assert tilt < 0.5 and yaw < 1.5


def test_rocking_during_alignment_is_not_taken_for_gyro_bias():
    """Slow steady-looking rates while aligning (a hand-held or rocking vehicle): a gyro mean
    would read them as a bias of up to ATT_BIAS_MAX and tilt the estimate for half a minute.
    (Below about 0.02 rad/s over the 0.5 s, rotation and bias cannot be told apart.)"""
    for traj in (Trajectory(roll=Signal(0.0, 0.0, (D(4), 0.7, 0.0))),              # 0.05 rad/s roll
                 Trajectory(pitch=Signal(0.0, 0.0, (D(2), 1.0, 0.3))),             # 0.03 rad/s
                 Trajectory(yaw=Signal(0.0, 0.0, (D(15), 0.25, 0.0)))):            # 0.065 rad/s yaw
        est = Estimator(config(mag_decl_rad=decl_of(FIELD_NED)))
        out = Synth(traj, Sensors(seed=9)).run(est, 10.0)
        b = est.status.gyro_bias_frd_rad_s
        assert max(abs(v) for v in b) < 0.004, b
        assert max(tilt_err_deg(e, tr) for tr, e in out[125:]) < 1.0


@pytest.mark.parametrize("yaw_deg", [-170.0, -90.0, 0.0, 45.0, 135.0, 179.0])
@pytest.mark.parametrize("decl_deg", [0.0, 12.0])
def test_heading_from_mag_with_tilt_and_declination(yaw_deg, decl_deg):
    bh, bz = 0.21, 0.43
    field = (bh * math.cos(D(decl_deg)), bh * math.sin(D(decl_deg)), bz)
    traj = Trajectory.static(D(-15), D(10), D(yaw_deg))
    est = Estimator(config(mag_decl_rad=D(decl_deg)))
    out = Synth(traj, Sensors(seed=5, field_ned=field)).run(est, 1.0)
    tr, e = out[-1]
    assert angle_err_deg(e.yaw_rad, D(yaw_deg)) < 0.7


def test_mag_corrects_yaw_only():
    """A magnetometer disagreeing in heading and inclination moves yaw, never roll or pitch."""
    traj = Trajectory.static(0.0, 0.0, 0.0)
    bad = (0.21 * math.cos(D(30)), 0.21 * math.sin(D(30)), 0.60)  # 30 deg heading, steeper dip
    synth = Synth(traj, Sensors(seed=6, field_ned=(0.21, 0.0, 0.43), gyro_sd=0.0, accel_sd=0.0,
                                mag_sd=0.0, gps_vel_sd=0.0))
    est = Estimator()
    synth.run(est, 1.0)
    synth.s.field_ned = bad
    out = synth.run(est, 10.0)
    tr, e = out[-1]
    assert max(tilt_err_deg(e, tr) for tr, e in out) < 0.05
    # yaw follows the bad heading (ATT_W_MAG = 0.1/s plus the bias integrator: most of the way)
    assert 10.0 < angle_err_deg(e.yaw_rad, 0.0) < 35.0


def test_accel_far_from_g_is_not_used():
    """2 s of a 1.6 g sideways push (a knock, a crash): attitude rides on the gyro."""
    traj = Trajectory.static(0.0, 0.0, 0.0)
    synth = Synth(traj, Sensors(seed=7))
    est = Estimator()
    synth.run(est, 1.0)
    synth.s.accel_bias = (1.6 * 9.80665, 0.0, 0.0)
    out = synth.run(est, 2.0)
    assert max(tilt_err_deg(e, tr) for tr, e in out) < 0.5


def test_acc_comp_keeps_tilt_during_sustained_acceleration():
    """Sideways acceleration of 2.5 m/s^2 decaying over 5 s, body level: the accelerometer alone
    pulls the estimate towards atan(2.5 / g) (14 deg); GPS-measured acceleration removes most."""
    def run(acc_comp):
        w = 0.3  # east(t) = A (1 - cos(w (t - 1))): acceleration 2.5 cos(w (t - 1)) from t = 1 s
        traj = Trajectory(e=Signal(2.5 / w ** 2, 0.0, (2.5 / w ** 2, w, -math.pi / 2), t0=1.0))
        est = Estimator(config(acc_comp=acc_comp, mag_decl_rad=decl_of(FIELD_NED)))
        out = Synth(traj, Sensors(seed=8)).run(est, 8.0)
        return max(tilt_err_deg(e, tr) for tr, e in out[300:])
    with_comp, without = run(True), run(False)
    assert with_comp < 1.5
    assert without > 2.0 * with_comp


def test_a_start_turning_fast_is_a_start_in_flight_without_alignment():
    """In flight the accelerometer reads the thrust: no high-gain alignment on it, valid at once."""
    spin = Trajectory(roll=Signal(0.0, 0.0, (0.3, 5.0, 0.0)))  # 1.5 rad/s at t = 0
    est = Estimator(config(mag_decl_rad=decl_of(FIELD_NED)))
    out = Synth(spin, Sensors(seed=2)).run(est, 1.0)
    assert out[0][1].attitude_valid and est.status.attitude_ok
    assert max(tilt_err_deg(e, tr) for tr, e in out) < 1.0  # the gyro carries it
    still = Estimator(config(mag_decl_rad=decl_of(FIELD_NED)))
    out = Synth(Trajectory.static(), Sensors(seed=2)).run(still, 0.2)
    assert not out[-1][1].attitude_valid  # at rest: the usual alignment
