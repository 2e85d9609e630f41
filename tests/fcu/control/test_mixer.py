import itertools
import math
import random

import pytest

from fcuemu.fcu.control.mixer import Allocation, AllocationError, Mixer, MixerConfig, Rotor
from fcuemu.fcu.params import ParamRegistry
from fcuemu.tools.airframes import model_params

X = 0.15


def x_frame(ct=6.0, km=0.05, idle=0.0):
    rot = [Rotor(X, X, 0, ct, km), Rotor(-X, -X, 0, ct, km), Rotor(X, -X, 0, ct, -km), Rotor(-X, X, 0, ct, -km)]
    return MixerConfig(tuple(rot), idle_u=idle, thr_mdl_fac=1.0)


def plus_frame(l=0.225, ct=2.3, km=0.038, idle=0.0):
    rot = [Rotor(0, l, 0, ct, km), Rotor(0, -l, 0, ct, km), Rotor(l, 0, 0, ct, -km), Rotor(-l, 0, 0, ct, -km)]
    return MixerConfig(tuple(rot), idle_u=idle, thr_mdl_fac=1.0)


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(len(b))) for j in range(len(b[0]))] for i in range(len(a))]


@pytest.mark.parametrize("cfg", [x_frame(), plus_frame(), x_frame(ct=5.9, km=0.056)])
def test_allocation_inverse_is_exact(cfg):
    a = Allocation(cfg)
    eye = matmul(a.eff, a.mix)
    for i, j in itertools.product(range(4), range(4)):
        assert eye[i][j] == pytest.approx(1.0 if i == j else 0.0, abs=1e-12)
    # and physically: B @ mix / scale is the identity as well
    eye2 = matmul(a.B, a.mix)
    for i, j in itertools.product(range(4), range(4)):
        assert eye2[i][j] * a.scale[j] == pytest.approx(1.0 if i == j else 0.0, abs=1e-12)


def test_px4_normalization_x_and_plus():
    ax = Allocation(x_frame())
    r = 1 / math.sqrt(2)
    # PX4 quad X: roll -+0.707 (motor 1 front-right gets -roll), pitch, yaw +-1, thrust 1
    assert [row[0] for row in ax.mix] == pytest.approx([-r, r, r, -r])
    assert [row[1] for row in ax.mix] == pytest.approx([r, -r, r, -r])
    assert [row[2] for row in ax.mix] == pytest.approx([1, 1, -1, -1])
    assert [row[3] for row in ax.mix] == pytest.approx([1, 1, 1, 1])
    ap = Allocation(plus_frame())
    assert [row[0] for row in ap.mix] == pytest.approx([-1, 1, 0, 0])
    assert [row[1] for row in ap.mix] == pytest.approx([0, 0, 1, -1])
    assert [row[2] for row in ap.mix] == pytest.approx([1, 1, -1, -1])
    # unit conversions: normalized 1 = differential of the mix column in N m
    assert ap.torque_per_unit[0] == pytest.approx(2 * 0.225 * 2.3)
    assert ax.torque_per_unit[0] == pytest.approx(4 * r * X * 6.0)
    assert ap.torque_per_unit[2] == pytest.approx(4 * 0.038 * 2.3)
    assert ap.thrust_per_unit == pytest.approx(4 * 2.3)
    tq, th = ap.physical_to_normalized((1.035, 0.0, 0.0), 4.6)
    assert tq[0] == pytest.approx(1.035 / (2 * 0.225 * 2.3)) and th == pytest.approx(0.5)


def test_seed003_thrust_torque_matrix_is_our_effectiveness():
    """Seed 003 §6.5: [T, tau_phi, tau_theta, tau_psi] = A [w1^2..w4^2], d = 0.176777, SI ct/cq."""
    d, ct, cq = 0.176777, 7.829493e-6, 4.386194e-7
    A = [[ct, ct, ct, ct], [-d * ct, d * ct, d * ct, -d * ct], [-d * ct, -d * ct, d * ct, d * ct],
         [-cq, cq, -cq, cq]]
    # PX4 motor 1..4 = seed rotor 4, 2, 3, 1 (sim/airframes/seed003.toml)
    seed_of = [3, 1, 2, 0]
    rotors = [(d, d, 0, 1, ct, cq), (-d, -d, 0, 1, ct, cq), (d, -d, 0, -1, ct, cq), (-d, d, 0, -1, ct, cq)]
    w_max = 870.0
    p = ParamRegistry()
    p.set_defaults(model_params(1.2, (1.15e-2, 1.15e-2, 2.21e-2), rotors, w_max, 87.0, 7.5e-5))
    a = Allocation(MixerConfig.from_params(p))
    # our B is per thrust fraction f = w^2 / w_max^2; rows roll, pitch, yaw, thrust
    ours = [[v / w_max ** 2 for v in row] for row in a.B]
    theirs = {0: A[1], 1: A[2], 2: A[3], 3: A[0]}
    for row in range(4):
        for m in range(4):
            assert ours[row][m] == pytest.approx(theirs[row][seed_of[m]], rel=1e-6)


def test_seed001_err2inputs_is_our_plus_inverse():
    """Seed 001 err2inputs (z up, x fwd, y left): w^2 from err (torque = -I err) and total = sum w^2."""
    m, L, k, b, I = 0.5, 0.25, 3e-6, 1e-7, (5e-3, 5e-3, 1e-2)

    def err2inputs(e1, e2, e3, total):
        return [total / 4 - (2 * b * e1 * I[0] + e3 * I[2] * k * L) / (4 * b * k * L),
                total / 4 + e3 * I[2] / (4 * b) - (e2 * I[1]) / (2 * k * L),
                total / 4 - (-2 * b * e1 * I[0] + e3 * I[2] * k * L) / (4 * b * k * L),
                total / 4 + e3 * I[2] / (4 * b) + (e2 * I[1]) / (2 * k * L)]

    w_max = 905.0
    rotors = [(0, L, 0, 1, k, b), (0, -L, 0, 1, k, b), (L, 0, 0, -1, k, b), (-L, 0, 0, -1, k, b)]
    p = ParamRegistry()
    p.set_defaults(model_params(m, I, rotors, w_max, 0.0, 0.0))
    mx = Mixer(MixerConfig.from_params(p))
    a = mx.alloc
    random.seed(3)
    checked = 0
    while checked < 20:
        e1, e2, e3 = random.uniform(-30, 30), random.uniform(-30, 30), random.uniform(-2, 2)
        total = random.uniform(0.4, 0.6) * 4 * w_max ** 2
        seed = err2inputs(e1, e2, e3, total)            # seed rotors 1..4 (1 left, 2 rear, 3 right, 4 front)
        if not all(0.0 < s < w_max ** 2 for s in seed):
            continue                                    # only where the seed's inverse is feasible
        checked += 1
        # seed torques (z up): tau_x = -Ix e1, tau_y(left) = -Iy e2, tau_z(up) = -Iz e3. In FRD:
        # x same, y and z flip. Seed 001's spins are the mirror of PX4's (airframe file), so the
        # yaw torque our rotors must make for the same w^2 pattern is the negative again.
        tau = (-I[0] * e1, I[1] * e2, -I[2] * e3)
        tq, th = a.physical_to_normalized(tau, k * total)
        u = mx.mix(*tq, th)
        w2 = [(ui * w_max) ** 2 for ui in u]
        # PX4 motor 1 right = seed 3, 2 left = seed 1, 3 front = seed 4, 4 rear = seed 2
        assert w2 == pytest.approx([seed[2], seed[0], seed[3], seed[1]], rel=1e-6)  # float32 params


def test_hover_outputs_and_thrust_model():
    mx = Mixer(plus_frame())
    assert mx.mix(0, 0, 0, 0.25) == pytest.approx((0.5,) * 4)   # f = u^2
    assert mx.sat_pos == (False,) * 3 and mx.sat_neg == (False,) * 3
    lin = Mixer(MixerConfig(plus_frame().rotors, 0.0, 0.0))
    assert lin.mix(0, 0, 0, 0.25) == pytest.approx((0.25,) * 4)
    half = Allocation(MixerConfig(plus_frame().rotors, 0.0, 0.5))
    for u in (0.0, 0.1, 0.5, 0.9, 1.0):
        assert half.f_to_u(half.u_to_f(u)) == pytest.approx(u)


def test_disarmed_all_zero_and_armed_idle():
    mx = Mixer(x_frame(idle=0.1))
    assert mx.mix(0.3, 0.2, 0.1, 0.5, armed=False) == (0.0,) * 4
    u = mx.mix(0.0, 0.0, 0.0, 0.0)
    assert u == pytest.approx((0.1,) * 4)                        # idle command while armed
    assert all(s == -1 for s in mx.actuator_sat)


def test_saturation_keeps_roll_pitch_authority_over_thrust():
    mx = Mixer(x_frame())
    f_roll = 0.3
    mx.mix(f_roll, 0.0, 0.0, 0.95)        # full throttle + roll: thrust gives way
    a = mx.alloc
    allocated = [sum(a.eff[j][i] * mx.f[i] for i in range(4)) for j in range(4)]
    assert allocated[0] == pytest.approx(f_roll)
    assert allocated[3] < 0.95
    assert max(mx.f) == pytest.approx(1.0)
    assert mx.sat_pos == (False, False, False)       # torque fully delivered


def test_no_airmode_thrust_never_raised_roll_reduced_instead():
    mx = Mixer(x_frame())
    mx.mix(0.5, 0.0, 0.0, 0.1)
    a = mx.alloc
    allocated = [sum(a.eff[j][i] * mx.f[i] for i in range(4)) for j in range(4)]
    assert allocated[3] <= 0.1 + 1e-6                 # thrust not raised to make room
    assert 0.0 < allocated[0] < 0.5                   # roll reduced
    assert mx.sat_pos[0] and not mx.sat_neg[0]
    mx.mix(-0.5, 0.0, 0.0, 0.1)
    assert mx.sat_neg[0] and not mx.sat_pos[0]


def test_yaw_has_lowest_priority():
    mx = Mixer(x_frame())
    mx.mix(0.4, 0.0, 1.0, 0.5)
    a = mx.alloc
    allocated = [sum(a.eff[j][i] * mx.f[i] for i in range(4)) for j in range(4)]
    assert allocated[0] == pytest.approx(0.4, abs=1e-9)
    assert allocated[2] < 1.0
    assert mx.sat_pos == (False, False, True)
    assert min(mx.f) >= 0.0 and max(mx.f) <= 1.0


def test_random_setpoints_stay_in_bounds_and_flags_are_consistent():
    mx = Mixer(x_frame(idle=0.1))
    random.seed(7)
    lo = mx.alloc.f_min
    for _ in range(3000):
        c = [random.uniform(-1.5, 1.5) for _ in range(3)] + [random.uniform(0.0, 1.2)]
        u = mx.mix(*c)
        assert all(0.1 - 1e-12 <= x <= 1.0 for x in u)
        assert all(lo - 1e-12 <= f <= 1.0 + 1e-12 for f in mx.f)
        for j in range(3):
            assert not (mx.sat_pos[j] and mx.sat_neg[j])
            if mx.sat_pos[j]:
                assert mx.unallocated[j] > 0
            if mx.sat_neg[j]:
                assert mx.unallocated[j] < 0


def test_generic_and_unrolled_paths_agree():
    mx = Mixer(plus_frame(idle=0.1))
    random.seed(11)
    for _ in range(2000):
        c = [random.uniform(-1.5, 1.5) for _ in range(3)] + [random.uniform(0.0, 1.2)]
        u4 = mx._mix4(*c)
        s4 = (mx.sat_pos, mx.sat_neg, mx.actuator_sat, mx.unallocated)
        un = mx._mix_n(*c)
        assert u4 == un and s4 == (mx.sat_pos, mx.sat_neg, mx.actuator_sat, mx.unallocated)


def test_singular_geometry_is_refused():
    rot = tuple(Rotor(0.1, 0.1, 0, 5.0, 0.05) for _ in range(4))
    with pytest.raises(AllocationError):
        Allocation(MixerConfig(rot))
    with pytest.raises(AllocationError):
        Allocation(MixerConfig(tuple(Rotor(X, X, 0, 5.0, 0.0) for _ in range(3))))


def test_status_topic():
    mx = Mixer(x_frame())
    mx.mix(0.5, 0.0, 0.0, 0.1)
    st = mx.status(123)
    assert st.time_us == 123 and not st.torque_achieved and st.saturation_positive[0]
