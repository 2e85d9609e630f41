"""Closed-loop flights with the plant and true state (no estimator): step responses per airframe."""

import math

import pytest

from control_harness import AIRFRAMES, Run, step_metrics
from fcuemu.fcu.control.attitude import euler_to_quat
from fcuemu.fcu.topics import AttitudeSetpoint, TrajectorySetpoint
from fcuemu.tools.airframes import SEED000_PRESETS, SEED000_TABLES

MODES = (0, 1, 2)


def tsp(x, y, z, yaw=0.0):
    return TrajectorySetpoint(0, (x, y, z), yaw_rad=yaw)


def att(r, p, y, thr):
    return AttitudeSetpoint(0, euler_to_quat(r, p, y), (0.0, 0.0, -thr))


def settled_quiet(run: Run, what: str, axis: int, seconds: float, tol: float):
    """No oscillation left: peak-to-peak of the last `seconds` below tol."""
    y = run.series(what, axis)[-int(seconds / 0.004):]
    return max(y) - min(y) < tol


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("af", AIRFRAMES)
def test_hover_holds(af, mode):
    r = Run(af, {"ATT_CTRL_MODE": mode}).fly(5.0, sp=tsp(0.0, 0.0, -10.0))
    for i in range(3):
        assert all(abs(v - (0, 0, -10)[i]) < 0.01 for v in r.series("pos", i))
    assert all(abs(v) < 1e-3 for v in r.series("euler", 0))


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("af", AIRFRAMES)
def test_z_step(af, mode):
    r = Run(af, {"ATT_CTRL_MODE": mode}).fly(6.0, sp=tsp(0.0, 0.0, -11.0))
    m = step_metrics(r.t, r.series("pos", 2), -10.0, -11.0)
    assert m["overshoot"] < 0.05 and m["settle"] < 3.0 and m["final_err"] < 0.01, m
    assert settled_quiet(r, "pos", 2, 2.0, 0.01)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("af", AIRFRAMES)
def test_x_step(af, mode):
    r = Run(af, {"ATT_CTRL_MODE": mode}).fly(8.0, sp=tsp(1.0, 0.0, -10.0))
    m = step_metrics(r.t, r.series("pos", 0), 0.0, 1.0)
    assert m["overshoot"] < 0.15 and m["rise"] < 2.0 and m["settle"] < 5.0 and m["final_err"] < 0.02, m
    assert max(abs(v) for v in r.series("pos", 2)) < 10.05     # altitude held while moving
    assert settled_quiet(r, "pos", 0, 2.0, 0.03)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("af", AIRFRAMES)
def test_yaw_step(af, mode):
    r = Run(af, {"ATT_CTRL_MODE": mode}).fly(5.0, sp=tsp(0.0, 0.0, -10.0, math.radians(90)))
    m = step_metrics(r.t, r.series("euler", 2), 0.0, math.radians(90))
    assert m["overshoot"] < 0.05 and m["settle"] < 1.2 and m["final_err"] < math.radians(1.5), m
    # the rate/angle integrators leave a slow tail of < 1.5 deg (PX4 yaw gains); no oscillation
    assert settled_quiet(r, "euler", 2, 2.0, math.radians(1.5))


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("af", AIRFRAMES)
def test_attitude_step_each_law(af, mode):
    r = Run(af, {"ATT_CTRL_MODE": mode})
    h = r.params["MPC_THR_HOVER"]
    r.fly(0.5, att_sp=att(0, 0, 0, h)).fly(1.5, att_sp=att(math.radians(20), math.radians(-10), 0, h))
    for axis, target in ((0, 20.0), (1, -10.0)):
        m = step_metrics(r.t, r.series("euler", axis), 0.0, math.radians(target), t0=0.5)
        assert m["overshoot"] < 0.06 and m["rise"] < 0.3 and m["settle"] < 0.5, (axis, m)
        assert m["final_err"] < math.radians(0.6), (axis, m)


@pytest.mark.parametrize("af", AIRFRAMES)
def test_rate_step(af):
    r = Run(af)
    h = r.params["MPC_THR_HOVER"]
    r.fly(0.2, rates_sp=(0.0, 0.0, 0.0), thrust=h).fly(0.4, rates_sp=(1.0, 0.0, 0.0), thrust=h)
    m = step_metrics(r.t, r.series("rates", 0), 0.0, 1.0, t0=0.2, band=0.1)
    assert m["overshoot"] < 0.1 and m["rise"] < 0.12 and m["settle"] < 0.15, m


@pytest.mark.parametrize("af", ("seed000", "seed003"))
def test_saturation_keeps_attitude_authority_at_full_thrust(af):
    """Full thrust while rolling: thrust gives way, the roll step is tracked like at hover."""
    r = Run(af)
    r.fly(0.3, att_sp=att(0, 0, 0, 1.0)).fly(1.0, att_sp=att(math.radians(20), 0, 0, 1.0))
    m = step_metrics(r.t, r.series("euler", 0), 0.0, math.radians(20), t0=0.3)
    assert m["overshoot"] < 0.1 and m["settle"] < 0.6, m
    assert max(max(u) for u in r.series_u()) <= 1.0


def test_anti_windup_rate_integrator_held_while_saturated():
    """A rate the vehicle cannot reach at low thrust: the allocator flags stop the integrator."""
    r = Run("luukkonen")
    r.fly(0.3, rates_sp=(20.0, 0.0, 0.0), thrust=0.08)
    assert r.chain.mixer.sat_pos[0]
    assert r.series("rates", 0)[-1] < 10.0
    assert abs(r.chain.rate_ctrl.integral[0]) < 1e-9
    # without the flags (as if the allocator never reported) it winds up to the limit
    r2 = Run("luukkonen")
    for _ in range(250):      # (error below 400 deg/s, where PX4's I-factor would fade the I gain)
        r2.chain.rate_ctrl.update((6.0, 0.0, 0.0), (3.0, 0.0, 0.0), 0.004)
    assert r2.chain.rate_ctrl.integral[0] == pytest.approx(0.3)


def test_anti_windup_position_climb_at_thrust_limit_no_overshoot():
    r = Run("seed003", {"MPC_THR_MAX": 0.6, "MPC_Z_VEL_MAX_UP": 8.0})
    r.fly(12.0, sp=tsp(0.0, 0.0, -30.0))
    m = step_metrics(r.t, r.series("pos", 2), -10.0, -30.0)
    assert m["overshoot"] < 0.03 and m["final_err"] < 0.05, m


def test_wind_is_rejected():
    r = Run("luukkonen", wind=(3.0, -2.0, 0.0)).fly(15.0, sp=tsp(0.0, 0.0, -10.0))
    assert abs(r.series("pos", 0)[-1]) < 0.05 and abs(r.series("pos", 1)[-1]) < 0.05


def test_position_at_50_hz():
    r = Run("seed000", pos_div=5).fly(8.0, sp=tsp(1.0, 0.0, -10.0))
    m = step_metrics(r.t, r.series("pos", 0), 0.0, 1.0)
    assert m["overshoot"] < 0.15 and m["settle"] < 5.0, m


def test_seed000_backstepping_preset_flies_on_every_airframe():
    for af in AIRFRAMES:
        r = Run(af, SEED000_PRESETS["backstepping"])
        h = r.params["MPC_THR_HOVER"]
        r.fly(0.5, att_sp=att(0, 0, 0, h)).fly(2.0, att_sp=att(math.radians(10), math.radians(10), 0, h))
        for axis in (0, 1):
            m = step_metrics(r.t, r.series("euler", axis), 0.0, math.radians(10), t0=0.5)
            assert m["overshoot"] < 0.05 and m["settle"] < 1.0, (af, axis, m)


def test_seed000_table3_roll_gains_limit_cycle():
    """The decision behind the preset: c1, c2 = 27.79, 285.74 do not fly with 20 ms motors at 250 Hz."""
    c = SEED000_TABLES["backstepping"]
    r = Run("seed000", {"ATT_CTRL_MODE": 2, **{f"BS_C{i}": c[f"c{i}"] for i in range(1, 7)}})
    h = r.params["MPC_THR_HOVER"]
    r.fly(0.5, att_sp=att(0, 0, 0, h)).fly(1.5, att_sp=att(math.radians(10), 0, 0, h))
    late = r.series("euler", 0)[-100:]
    assert max(late) - min(late) > math.radians(0.5)      # still oscillating (~14 Hz) after 1.5 s
    spread = max(max(u) - min(u) for u in r.series_u()[-100:])
    assert spread > 0.8                                    # motors banging between idle and full


def test_seed000_table2_attitude_pid_unusable():
    t, a = SEED000_TABLES["pid"], SEED000_TABLES["airframe"]
    kp = t["Kp_phi"] * a["l"] / a["Ix"]       # U2 as a thrust difference on the arm l (b1 = l / Ix)
    kd = t["Kd_phi"] * a["l"] / a["Ix"]
    r = Run("seed000", {"ATT_CTRL_MODE": 1, "EUL_ROLL_P": kp, "EUL_ROLL_D": kd, "EUL_ROLL_I": 0.0})
    h = r.params["MPC_THR_HOVER"]
    r.fly(0.5, att_sp=att(0, 0, 0, h)).fly(1.5, att_sp=att(math.radians(10), 0, 0, h))
    late = r.series("euler", 0)[-100:]
    assert max(late) - min(late) > math.radians(2.0)
