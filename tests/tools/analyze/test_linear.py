"""Hover linearisation: against an independent finite-difference check, the analytic hover model, and MIL."""

import math

import numpy as np
import pytest

from fcuemu.sim.airframe import load_airframe
from fcuemu.sim.dynamics import Model, derivatives
from fcuemu.tools.analyze.experiments import StepConfig, run_step
from fcuemu.tools.analyze.linear import analyse_axis, build_loop
from fcuemu.tools.analyze.linear_plant import firmware_params, linearise_plant
from fcuemu.tools.analyze.lti import margins
from fcuemu.tools.analyze.metrics import step_metrics

G0 = 9.80665


@pytest.fixture(scope="module", params=["luukkonen", "seed003"])
def lin(request):
    af = load_airframe(request.param)
    return af, linearise_plant(af, firmware_params(af))


def test_jacobian_matches_an_independent_forward_difference(lin):
    af, lp = lin
    model = Model(af)
    x0 = np.array(lp.hover.x0)
    c0 = np.array(lp.hover.w_cmd0)
    f0 = np.array(derivatives(list(x0), list(c0), model))
    # independent: one-sided differences with a different step, on the full 17-state
    A = np.zeros((17, 17))
    for j in range(17):
        h = 1e-5 * max(1.0, abs(x0[j]))
        xp = x0.copy()
        xp[j] += h
        A[:, j] = (np.array(derivatives(list(xp), list(c0), model)) - f0) / h
    B = np.zeros((17, 4))
    for j in range(4):
        h = 1e-5 * c0[j]
        cp = c0.copy()
        cp[j] += h
        B[:, j] = (np.array(derivatives(list(x0), list(cp), model)) - f0) / h
    scale_a = np.max(np.abs(A))
    assert np.max(np.abs(lp.A_full - A)) < 1e-5 * scale_a
    assert np.max(np.abs(lp.B_full - B)) < 1e-5 * np.max(np.abs(B))
    assert np.max(np.abs(f0[3:])) < 1e-9  # it is a hover: no acceleration


def test_reduced_model_is_the_analytic_hover_model(lin):
    af, lp = lin
    A, Bw = lp.A, lp.B_w
    ix = lp.index
    m = af.mass_kg
    w_h = np.array(lp.hover.w_cmd0)
    tau = af.motor_tau_s
    drag = af.drag_linear_kg_s[0] / m
    # translation: tilt -> acceleration (NED/FRD: pitch up accelerates backwards, roll right goes right)
    assert A[ix("vx"), ix("pitch")] == pytest.approx(-G0, rel=1e-6)
    assert A[ix("vy"), ix("roll")] == pytest.approx(G0, rel=1e-6)
    for v in ("vx", "vy", "vz"):
        assert A[ix(v), ix(v)] == pytest.approx(-drag, rel=1e-6)
    for k, r in enumerate(af.rotors):
        wk = ix(f"w{k + 1}")
        assert A[ix("vz"), wk] == pytest.approx(-2 * r.kt_n_per_rad2_s2 * w_h[k] / m, rel=1e-6)
        expect_p = -r.y_m * 2 * r.kt_n_per_rad2_s2 * w_h[k] / af.inertia_kg_m2[0]
        expect_q = r.x_m * 2 * r.kt_n_per_rad2_s2 * w_h[k] / af.inertia_kg_m2[1]
        expect_r = r.spin * 2 * r.kq_nm_per_rad2_s2 * w_h[k] / af.inertia_kg_m2[2]
        for row, e in (("p", expect_p), ("q", expect_q), ("r", expect_r)):
            assert A[ix(row), wk] == pytest.approx(e, rel=1e-6, abs=1e-9)
        assert A[wk, wk] == pytest.approx(-1.0 / tau, rel=1e-6)
        assert Bw[wk, k] == pytest.approx(1.0 / tau, rel=1e-6)
    for a, rate in (("roll", "p"), ("pitch", "q"), ("yaw", "r")):
        assert A[ix(a), ix(rate)] == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize("axis", ["roll", "pitch", "yaw", "z"])
def test_axis_transfer_functions_are_seed001s(lin, axis):
    """Gr, Gp (and yaw): k / (s^2 (s + 1/tau)); Gz: k / (s (s + A/m) (s + 1/tau)), k from the firmware's mixer."""
    af, lp = lin
    from fcuemu.fcu.control.chain import ControlChain

    alloc = ControlChain(firmware_params(af)).mixer.alloc
    tau = af.motor_tau_s
    loop = build_loop(af, axis, "pid", lp=lp)
    z, p, k = loop.plant_tf()
    assert len(z) == 0
    if axis == "z":
        expect_p = sorted([0.0, -af.drag_linear_kg_s[2] / af.mass_kg, -1.0 / tau])
        expect_k = alloc.thrust_per_unit / af.mass_kg / tau
    else:
        j = ("roll", "pitch", "yaw").index(axis)
        expect_p = [-1.0 / tau, 0.0, 0.0]
        expect_k = alloc.torque_per_unit[j] / af.inertia_kg_m2[j] / tau
    assert np.allclose(sorted(np.real(p)), sorted(expect_p), atol=1e-6 * max(1.0, 1.0 / tau))
    assert np.max(np.abs(np.imag(p))) < 1e-5
    assert k == pytest.approx(expect_k, rel=1e-6)


def test_margins_against_closed_forms():
    w = np.logspace(-2, 3, 20000)
    s = 1j * w
    k, a = 10.0, 1.0                      # L = k / (s (s + a)): |L| = 1 at w_c, PM = 90 - atan(w_c / a)
    m = margins(w, k / (s * (s + a)))
    wc = math.sqrt((-a * a + math.sqrt(a ** 4 + 4 * k * k)) / 2)
    assert m["w_gc_rad_s"] == pytest.approx(wc, rel=1e-3)
    assert m["pm_deg"] == pytest.approx(90 - math.degrees(math.atan(wc / a)), abs=0.05)
    assert math.isinf(m["gm_db"])
    m = margins(w, 2.0 / (s + 1) ** 3)    # phase -180 at sqrt 3, |L| = 2/8
    assert m["w_pc_rad_s"] == pytest.approx(math.sqrt(3), rel=1e-3)
    assert m["gm_db"] == pytest.approx(20 * math.log10(4.0), abs=0.01)


def test_linear_loop_predicts_the_mil_step():
    """The linearised firmware loop (roll, PX4 cascade) against a small MIL step: the rise times agree."""
    af = load_airframe("luukkonen")
    size = math.radians(2.0)
    loop = build_loop(af, "roll", "pid")
    t, y = loop.step(3.0, size)
    ml = step_metrics(np.concatenate([[-0.1], t]), np.concatenate([[0.0], y]), 0.0, size, 0.0)
    mm = run_step(StepConfig("roll", "pid", size, record_s=3.0)).metrics
    assert ml["rise_time_s"] == pytest.approx(mm["rise_time_s"], rel=0.05)
    r = analyse_axis(af, "roll", "pid")
    assert 60.0 < r["pm_deg"] < 85.0 and r["gm_db"] > 10.0   # the PX4 cascade is well damped
    bs = analyse_axis(af, "roll", "backstepping")
    assert bs["pm_deg"] < r["pm_deg"]                         # the seed laws have less phase margin
    assert 1.0 < r["bandwidth_rad_s"] * ml["rise_time_s"] < 4.0   # bandwidth x rise time ~ 2.2 (first order)


def test_seed001_printed_integral_sign_has_a_closed_loop_root_at_plus_0_80():
    """The firmware's own seed 001 loop (ATT_CTRL_MODE 3 on seed001, 20 ms motors), linearised: its
    printed `- Ki integral2` (ANG_KI = -5.5) puts a real root at +0.80 rad/s; the other sign is stable."""
    af = load_airframe("seed001")
    printed = analyse_axis(af, "roll", "seed001-pid", {"ANG_KI": -5.5})["cl_poles_s"]
    right = [complex(p) for p in printed if complex(p).real > 0]
    assert len(right) == 1 and abs(right[0].imag) < 1e-9 and right[0].real == pytest.approx(0.80, abs=0.01)
    fixed = [complex(p) for p in analyse_axis(af, "roll", "seed001-pid", {"ANG_KI": 5.5})["cl_poles_s"]]
    assert max(p.real for p in fixed) == pytest.approx(-0.205, abs=0.01)  # -0.20 +- 1.23j: slow, lightly damped
