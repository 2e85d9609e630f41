"""Position/velocity filter against an analytic trajectory with noisy IMU, mag, baro and GPS."""

import dataclasses
import math

from fcuemu.fcu.estimator import Estimator, EstimatorConfig

from .est_synth import FIELD_NED, Sensors, Signal, Synth, Trajectory, angle_err_deg, tilt_err_deg

HALF_PI = math.pi / 2


def flight(t0=2.0):
    """At rest until t0, then a 3-D figure: up to 2 m/s^2, 4 m/s, climbing 6 m, turning."""
    return Trajectory(
        n=Signal(15.0, 0.0, (15.0, 0.25, -HALF_PI), t0=t0),
        e=Signal(8.0, 0.0, (8.0, 0.5, -HALF_PI), t0=t0),
        d=Signal(-3.0, 0.0, (-3.0, 0.3, -HALF_PI), t0=t0),
        roll=Signal(0.0, 0.0, (0.15, 0.5, 0.0), t0=t0),
        pitch=Signal(0.0, 0.0, (-0.1, 0.35, 0.0), t0=t0),
        yaw=Signal(1.5, 0.0, (1.5, 0.2, -HALF_PI), t0=t0))


def sensors(**kw):
    base = dict(seed=11, accel_bias=(0.03, -0.02, 0.05), gyro_bias=(0.002, -0.0015, 0.001),
                baro_offset_m=6.0, mag_every=3, baro_every=5)
    base.update(kw)
    return Sensors(**base)


def make_estimator(**kw):
    cfg = dataclasses.replace(EstimatorConfig.default(), mag_decl_rad=math.atan2(FIELD_NED[1], FIELD_NED[0]),
                              **kw)
    return Estimator(cfg)


def errors(synth, tr, e):
    """(horizontal position, vertical position, horizontal velocity, vertical velocity) errors."""
    on, oe = synth.proj.project(e.ref_lat_deg, e.ref_lon_deg)  # the estimator's origin, truth frame
    pn, pe, pd = tr["pos"]
    dh = math.hypot(e.pos_ned_m[0] - (pn - on), e.pos_ned_m[1] - (pe - oe))
    dv = abs((e.ref_alt_amsl_m - e.pos_ned_m[2]) - (synth.s.alt0 - pd))
    vn, ve, vd = tr["vel"]
    return dh, dv, math.hypot(e.vel_ned_m_s[0] - vn, e.vel_ned_m_s[1] - ve), abs(e.vel_ned_m_s[2] - vd)


def rms(xs):
    return math.sqrt(sum(x * x for x in xs) / len(xs))


def test_tracks_a_3d_trajectory():
    synth = Synth(flight(), sensors())
    est = make_estimator()
    out = synth.run(est, 60.0)
    flying = [(tr, e) for tr, e in out if e.time_us >= 2_000_000]
    assert all(e.local_valid and e.global_valid for _, e in flying)
    errs = [errors(synth, tr, e) for tr, e in flying]
    h, v, vh, vv = zip(*errs)
    assert rms(h) < 0.3 and max(h) < 0.8, (rms(h), max(h))
    assert rms(v) < 0.4 and max(v) < 1.0, (rms(v), max(v))
    assert rms(vh) < 0.12 and max(vh) < 0.4, (rms(vh), max(vh))
    assert rms(vv) < 0.12 and max(vv) < 0.4, (rms(vv), max(vv))
    assert max(tilt_err_deg(e, tr) for tr, e in flying) < 1.5
    assert max(angle_err_deg(e.yaw_rad, tr["euler"][2]) for tr, e in flying) < 2.0
    # the reported accuracy is about the real one
    assert 0.1 < flying[-1][1].eph_m < 1.0 and 0.1 < flying[-1][1].epv_m < 1.5
    # accel_ned is the true acceleration, less noise
    a_err = [math.dist(e.accel_ned_m_s2, tr["acc"]) for tr, e in flying]
    assert rms(a_err) < 0.25


def test_gps_outage_dead_reckons_then_recovers():
    synth = Synth(flight(), sensors(seed=12))
    est = make_estimator()
    synth.run(est, 20.0)
    synth.gps_enabled = False
    dark = synth.run(est, 3.0)
    valid = [e for _, e in dark if e.local_valid]
    # valid until EKF2_NOAID_TOUT (1 s) after the last fusion, up to 0.1 s before the loss
    assert 0.89 <= len(valid) * 0.004 <= 1.0
    assert all(not e.global_valid for _, e in dark[-200:])
    h_err = [errors(synth, tr, e)[0] for tr, e in dark[:len(valid)]]
    assert max(h_err) < 2.0  # while still claimed valid
    v_err = [errors(synth, tr, e)[1] for tr, e in dark]
    assert max(v_err) < 1.0  # the baro holds the height: its offset was learnt
    synth.gps_enabled = True
    back = synth.run(est, 3.0)
    first = next(i for i, (_, e) in enumerate(back) if e.local_valid)
    assert first <= 25  # the first GPS sample
    assert max(errors(synth, tr, e)[0] for tr, e in back[first + 250:]) < 0.6


def test_gps_glitch_is_rejected():
    synth = Synth(flight(), sensors(seed=13))
    est = make_estimator()
    synth.run(est, 10.0)
    proj = synth.proj
    sample, gps, tr = synth.sample()
    while gps is None:
        est.update_imu(sample)
        sample, gps, tr = synth.sample()
    lat, lon = proj.reproject(tr["pos"][0] + 25.0, tr["pos"][1])  # a 25 m jump north
    est.update_gps(dataclasses.replace(gps, lat_deg=lat, lon_deg=lon, alt_amsl_m=gps.alt_amsl_m + 15.0))
    est.update_imu(sample)
    out = synth.run(est, 2.0)
    assert max(errors(synth, tr, e)[0] for tr, e in out) < 0.8
    assert max(errors(synth, tr, e)[1] for tr, e in out) < 1.0


def test_persistent_gps_offset_is_taken_after_the_timeout():
    """A GPS that jumps for good (a new satellite constellation): rejected by the gate, then
    accepted as the truth once nothing has been fused for GPS_TIMEOUT (PX4: reset to GPS)."""
    synth = Synth(flight(), sensors(seed=14))
    est = make_estimator()
    synth.run(est, 10.0)
    shift = 30.0
    orig = synth.proj
    synth.proj = type(orig)(*orig.reproject(shift, 0.0))  # every later fix 30 m north
    out = synth.run(est, 3.0)
    e = out[-1][1]
    tr = out[-1][0]
    on, oe = orig.project(e.ref_lat_deg, e.ref_lon_deg)
    assert abs(e.pos_ned_m[0] - (tr["pos"][0] + shift - on)) < 1.0
    assert e.local_valid
