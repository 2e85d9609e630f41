"""Linear analysis at hover: the plant's numerical Jacobians and the firmware's control code, linearised.

Nothing here re-implements a control law. Three pieces are linearised numerically, each by central
differences of the code that flies:

* the plant: `sim.dynamics.derivatives` at hover (x_dot = f(x, w_cmd)), A (17 x 17) and B (17 x 4), then
  reduced to small-angle coordinates at the level attitude: (roll, pitch, yaw) = 2 (qx, qy, qz), qw held
  (16 states; 20 with the DC motor model's armature currents);
* the plant input: the firmware's mixer (`ControlChain.mix`) and the plant's command map
  (`sim.motors.commands_from_controls`), from the normalised (roll, pitch, yaw torque, collective thrust)
  the controllers output to the rotor speed commands;
* the controller: one call of the firmware's attitude stage (`ControlChain.attitude`, 250 Hz) or position
  stage (`ControlChain.position`, 50 Hz) as a discrete map (state, reference, measurement) -> (state', output);
  its state is every `Pid` of the chain (integral, filtered derivative, previous measurement) or the
  position controller's velocity integral, restored before each evaluation. States no input reaches or
  that never reach the output are dropped (structural minimal realisation).

The loop is sampled as it runs in the firmware: the command is held over the control period (ZOH), the
controller sees the state at the sample (the estimator is taken as ideal - the MIL step responses include
it). Roll, pitch, yaw close at 250 Hz through the torque, z at 50 Hz through the collective thrust; the
horizontal axes (position -> attitude cascade, two rates) are not covered here.

Margins are those of the loop broken at the plant input (the normalised torque / thrust):
L(z) = -K_y(z) P_y(z); bandwidth is the -3 dB frequency of the closed loop from the setpoint.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from fcuemu.fcu.control.attitude import euler_to_quat
from fcuemu.fcu.control.chain import ControlChain
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.topics import NAN, AttitudeSetpoint, Estimate, TrajectorySetpoint
from fcuemu.sim.airframe import Airframe
from fcuemu.sim.dynamics import (N_STATE, P, QX, QY, QZ, VZ, W1, Model, dc_current_rates, derivatives, rest_state)
from fcuemu.sim.motors import commands_from_controls

from ..airframes import fcu_defaults
from .experiments import controller_params, set_params

FAST_DT = 1.0 / 250.0
SLOW_DT = 1.0 / 50.0
LINEAR_AXES = ("roll", "pitch", "yaw", "z")
RED_NAMES = ("x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw", "p", "q", "r", "w1", "w2", "w3", "w4")
INPUT_NAMES = ("roll_torque", "pitch_torque", "yaw_torque", "thrust")
_AXIS_IDX = {"roll": 0, "pitch": 1, "yaw": 2}


# ======================================================================================= plant
def jacobian(fun, x0, eps_rel: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of fun (R^n -> R^m) at x0; steps eps_rel * max(1, |x_j|)."""
    x0 = np.asarray(x0, dtype=float)
    f0 = np.asarray(fun(x0), dtype=float)
    out = np.zeros((len(f0), len(x0)))
    for j in range(len(x0)):
        h = eps_rel * max(1.0, abs(x0[j]))
        xp, xm = x0.copy(), x0.copy()
        xp[j] += h
        xm[j] -= h
        out[:, j] = (np.asarray(fun(xp)) - np.asarray(fun(xm))) / (2.0 * h)
    return out


@dataclass
class HoverPoint:
    x0: list                 # 17-state (sim.dynamics order)
    w_cmd0: tuple            # rad/s
    i0: tuple                # DC armature currents (A), () for the lag model
    u0: tuple                # the firmware's motor outputs at hover (0..1)
    thrust0: float           # normalised collective


def firmware_params(af: Airframe, controller: str = "pid", extra: dict | None = None) -> ParamRegistry:
    """The registry the firmware would fly with on this airframe (defaults + controller + extra)."""
    reg = ParamRegistry()
    reg.set_defaults(fcu_defaults(af))
    p = controller_params(controller)
    p.update(extra or {})
    set_params(reg, p)
    return reg


def _input_map(chain: ControlChain, af: Airframe, v: np.ndarray) -> list:
    """Normalised (roll, pitch, yaw, thrust) -> rotor speed commands, through the firmware's mixer and the
    plant's command map: the path a controller output takes."""
    u = chain.mix((float(v[0]), float(v[1]), float(v[2])), float(v[3]), True)
    return list(commands_from_controls(u, True, af.omega_min_rad_s, af.omega_max_rad_s))


def hover_point(af: Airframe, params: ParamRegistry, model: Model) -> HoverPoint:
    """Level hover at rest: the collective whose rotor speeds carry the weight (solved through the mixer)."""
    chain = ControlChain(params)
    g = model.gravity_m_s2
    x_rest = rest_state((0.0, 0.0, -10.0), 0.0)

    def vz_dot(thr: float, w_cmd=None) -> float:
        w = w_cmd or _input_map(chain, af, np.array([0.0, 0.0, 0.0, thr]))
        ws = _steady_speeds(model, w)
        x = x_rest[:W1] + ws
        return derivatives(x, w, model, (0.0, 0.0, 0.0), _steady_currents(model, ws))[VZ]

    lo, hi = 0.05, 1.0
    for _ in range(80):  # bisection: vz_dot(thr) decreases with thrust
        mid = 0.5 * (lo + hi)
        if vz_dot(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    thr = 0.5 * (lo + hi)
    w_cmd = tuple(_input_map(chain, af, np.array([0.0, 0.0, 0.0, thr])))
    ws = _steady_speeds(model, w_cmd)
    u = tuple(chain.mixer.u)
    del g
    return HoverPoint(x_rest[:W1] + ws, w_cmd, tuple(_steady_currents(model, ws) or ()), u, thr)


def _steady_speeds(model: Model, w_cmd) -> list:
    if model.dc is None:
        return [float(w) for w in w_cmd]
    wm = model.omega_max_rad_s
    return [model.dc.steady_speed(v * c / wm, k) for v, c, k in zip(model.dc_supply_v, w_cmd, model.kq)]


def _steady_currents(model: Model, ws) -> list | None:
    if model.dc is None:
        return None
    return [model.dc.steady_current(w, k) for w, k in zip(ws, model.kq)]


@dataclass
class LinearPlant:
    """Continuous small-signal model at hover in reduced coordinates."""
    A: np.ndarray
    B_w: np.ndarray          # per rotor speed command (rad/s)
    B: np.ndarray            # per normalised (roll, pitch, yaw torque, thrust): B_w @ V
    V: np.ndarray            # d w_cmd / d (normalised inputs), the mixer's linearisation
    names: tuple
    hover: HoverPoint
    A_full: np.ndarray       # the 17 (21) state Jacobians before the reduction
    B_full: np.ndarray

    def index(self, name: str) -> int:
        return self.names.index(name)


def full_derivatives(model: Model):
    """x_dot of the full state (17, or 21 with the DC currents appended) as a function of (x, w_cmd)."""
    def fun(xf, w):
        x = list(xf[:N_STATE])
        if model.dc is None:
            return derivatives(x, list(w), model)
        cur = list(xf[N_STATE:])
        return derivatives(x, list(w), model, (0.0, 0.0, 0.0), cur) + dc_current_rates(x, list(w), model, cur)
    return fun


def linearise_plant(af: Airframe, params: ParamRegistry, model: Model | None = None) -> LinearPlant:
    model = model or Model(af)
    hp = hover_point(af, params, model)
    fun = full_derivatives(model)
    xf0 = np.array(hp.x0 + list(hp.i0), dtype=float)
    c0 = np.array(hp.w_cmd0, dtype=float)
    A_full = jacobian(lambda x: fun(x, c0), xf0)
    B_full = jacobian(lambda c: fun(xf0, c), c0)
    n_full = len(xf0)
    extra = n_full - N_STATE
    names = RED_NAMES + tuple(f"i{k}" for k in range(1, extra + 1))
    # reduction: reduced -> full (T), full -> reduced (Pm); attitude = 2 q_xyz at q = identity
    T = np.zeros((n_full, len(names)))
    Pm = np.zeros((len(names), n_full))
    full_of = list(range(0, 6)) + [QX, QY, QZ] + list(range(P, n_full))
    for r_, f_ in enumerate(full_of):
        scale = 2.0 if f_ in (QX, QY, QZ) else 1.0
        T[f_, r_] = 1.0 / scale
        Pm[r_, f_] = scale
    A = _clean(Pm @ A_full @ T)
    B_w = _clean(Pm @ B_full)
    chain = ControlChain(params)
    V = jacobian(lambda v: _input_map(chain, af, v), np.array([0.0, 0.0, 0.0, hp.thrust0]), 1e-6)
    return LinearPlant(A, B_w, _clean(B_w @ V), V, names, hp, A_full, B_full)


def _clean(m: np.ndarray, rel: float = 1e-9) -> np.ndarray:
    """Zero the finite-difference noise: entries below rel times the matrix' largest."""
    m = np.array(m, dtype=float)
    m[np.abs(m) < rel * max(1e-300, float(np.max(np.abs(m))))] = 0.0
    return m


# ================================================================================ controller
@dataclass
class DiscreteController:
    """s' = Ac s + Bc [r, y...]; u = Cc s + Dc [r, y...] (one firmware call per dt)."""
    Ac: np.ndarray
    Bc: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray
    dt: float
    inputs: tuple
    states: tuple


def _fd_map(fun, s0: np.ndarray, i0: np.ndarray, eps: float = 1e-6):
    """Central differences of (s, inp) -> (s', out)."""
    ns, ni = len(s0), len(i0)
    s1, o1 = fun(s0, i0)
    Ac, Bc = np.zeros((ns, ns)), np.zeros((ns, ni))
    Cc, Dc = np.zeros((1, ns)), np.zeros((1, ni))
    for j in range(ns + ni):
        h = eps
        if j < ns:
            sp, sm = s0.copy(), s0.copy()
            sp[j] += h
            sm[j] -= h
            (ap, op), (am, om) = fun(sp, i0), fun(sm, i0)
            Ac[:, j] = (np.asarray(ap) - np.asarray(am)) / (2 * h)
            Cc[0, j] = (op - om) / (2 * h)
        else:
            k = j - ns
            ip, im = i0.copy(), i0.copy()
            ip[k] += h
            im[k] -= h
            (ap, op), (am, om) = fun(s0, ip), fun(s0, im)
            Bc[:, k] = (np.asarray(ap) - np.asarray(am)) / (2 * h)
            Dc[0, k] = (op - om) / (2 * h)
    return Ac, Bc, Cc, Dc


def _minimal(Ac, Bc, Cc, names):
    """Keep the states reachable from an input and reaching the output (structural)."""
    n = Ac.shape[0]
    nz = np.abs(Ac) > 1e-9
    np.fill_diagonal(nz, False)
    reach = set(np.nonzero(np.any(np.abs(Bc) > 1e-9, axis=1))[0])
    frontier = list(reach)
    while frontier:
        k = frontier.pop()
        for i in np.nonzero(nz[:, k])[0]:
            if i not in reach:
                reach.add(int(i))
                frontier.append(int(i))
    obs = set(np.nonzero(np.abs(Cc[0]) > 1e-9)[0])
    frontier = list(obs)
    while frontier:
        k = frontier.pop()
        for j in np.nonzero(nz[k, :])[0]:
            if j not in obs:
                obs.add(int(j))
                frontier.append(int(j))
    keep = sorted(int(k) for k in reach & obs)
    return keep, tuple(names[k] for k in keep) if n else ()


def linearise_attitude_controller(params: ParamRegistry, axis: str, hp: HoverPoint) -> DiscreteController:
    """The firmware's attitude stage (ATT_CTRL_MODE law + PX4 rate PID for mode 0) for one axis at 250 Hz.
    Inputs (reference angle, angle, body rate), output the normalised torque of that axis."""
    j = _AXIS_IDX[axis]
    chain = ControlChain(params)
    chain.mix((0.0, 0.0, 0.0), hp.thrust0, True)  # the mixer's last outputs (backstepping's Omega_r)
    pids = list(chain.rate_ctrl.pids) + list(chain.euler_ctrl.pids)
    names = tuple(f"{grp}[{k % 3}].{what}" for k, grp in enumerate(["rate"] * 3 + ["euler"] * 3)
                  for what in ("integral", "d_filt", "prev_meas"))

    def restore(s):
        for k, pid in enumerate(pids):
            pid.restore((float(s[3 * k]), float(s[3 * k + 1]), float(s[3 * k + 2]), True))

    def snap():
        return [v for pid in pids for v in pid.snapshot()[:3]]

    def fun(s, inp):
        restore(s)
        ang, rate, ref = [0.0] * 3, [0.0] * 3, [0.0] * 3
        ref[j], ang[j], rate[j] = inp
        est = Estimate(0, euler_to_quat(*ang), tuple(rate), ang[0], ang[1], ang[2], (0.0, 0.0, -10.0),
                       (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), attitude_valid=True, local_valid=True)
        sp = AttitudeSetpoint(0, euler_to_quat(*ref), (0.0, 0.0, -hp.thrust0), 0.0)
        out = chain.attitude(sp, est, FAST_DT, landed=False)[j]
        return snap(), out

    s0 = np.zeros(len(pids) * 3)
    Ac, Bc, Cc, Dc = _fd_map(fun, s0, np.zeros(3))
    keep, kept = _minimal(Ac, Bc, Cc, names)
    return DiscreteController(Ac[np.ix_(keep, keep)], Bc[keep], Cc[:, keep], Dc, FAST_DT,
                              ("ref", axis, "rate"), kept)


def linearise_z_controller(params: ParamRegistry, hp: HoverPoint) -> DiscreteController:
    """The firmware's position stage (PX4 PositionControl) for z at 50 Hz. Inputs (reference z, z, vz, az)
    in NED, output the normalised collective thrust."""
    chain = ControlChain(params)
    pc = chain.position_ctrl
    z0 = -10.0

    def fun(s, inp):
        pc.vel_int = [0.0, 0.0, float(s[0])]
        ref, z, vz, az = inp
        sp = TrajectorySetpoint(0, (0.0, 0.0, z0 + ref), (NAN, NAN, NAN), (NAN, NAN, NAN), 0.0, NAN)
        est = Estimate(0, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.0, 0.0, (0.0, 0.0, z0 + z), (0.0, 0.0, vz),
                       (0.0, 0.0, az), attitude_valid=True, local_valid=True)
        att = chain.position(sp, est, SLOW_DT, flying=True)
        return [pc.vel_int[2]], -att.thrust_body[2]

    Ac, Bc, Cc, Dc = _fd_map(fun, np.zeros(1), np.zeros(4))
    keep, kept = _minimal(Ac, Bc, Cc, ("vel_int_z",))
    return DiscreteController(Ac[np.ix_(keep, keep)], Bc[keep], Cc[:, keep], Dc, SLOW_DT, ("ref", "z", "vz", "az"), kept)


# ================================================================================ loops
@dataclass
class AxisLoop:
    axis: str
    plant: LinearPlant
    ctrl: DiscreteController
    # the axis' plant, continuous: input normalised torque/thrust, outputs = controller measurements
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    out_row: int              # which output row is the controlled variable
    sign: float               # report sign (z: altitude = -z)
    Ad: np.ndarray = None
    Bd: np.ndarray = None

    def __post_init__(self):
        Ad, Bd, _, _, _ = signal.cont2discrete((self.A, self.B, self.C, self.D), self.ctrl.dt, "zoh")
        self.Ad, self.Bd = Ad, Bd

    @property
    def dt(self) -> float:
        return self.ctrl.dt

    # -- transfer functions -------------------------------------------------------------------
    def plant_tf(self):
        """Continuous plant, normalised input -> controlled variable (sign-corrected): minimal (z, p, k)."""
        return ss_zpk(self.A, self.B, self.sign * self.C[self.out_row:self.out_row + 1],
                      self.sign * self.D[self.out_row:self.out_row + 1])

    def closed_loop_ss(self):
        """Discrete closed loop from the reference to the controlled variable: (A, B, C, D)."""
        Ad, Bd, C, D = self.Ad, self.Bd, self.C, self.D
        c = self.ctrl
        ny = C.shape[0]
        Bcr, Bcy = c.Bc[:, :1], c.Bc[:, 1:1 + ny]
        Dcr, Dcy = c.Dc[:, :1], c.Dc[:, 1:1 + ny]
        gain = 1.0 / (1.0 - (Dcy @ D).item())       # algebraic loop through a feed-through output (az)
        n, m = Ad.shape[0], c.Ac.shape[0]
        # u = gain (Cc s + Dcr r + Dcy C x)
        Ku_x, Ku_s, Ku_r = gain * (Dcy @ C), gain * c.Cc, gain * Dcr
        Acl = np.zeros((n + m, n + m))
        Acl[:n, :n] = Ad + Bd @ Ku_x
        Acl[:n, n:] = Bd @ Ku_s
        Acl[n:, :n] = Bcy @ (C + D @ Ku_x)
        Acl[n:, n:] = c.Ac + Bcy @ D @ Ku_s
        Bcl = np.vstack([Bd @ Ku_r, Bcr + Bcy @ D @ Ku_r])
        Ccl = np.hstack([C[self.out_row:self.out_row + 1] + D[self.out_row:self.out_row + 1] @ Ku_x,
                         D[self.out_row:self.out_row + 1] @ Ku_s])
        Dcl = D[self.out_row:self.out_row + 1] @ Ku_r
        return Acl, Bcl, Ccl, Dcl

    def loop_freq(self, w: np.ndarray) -> np.ndarray:
        """L(e^{jwT}) = -K_y P_y, broken at the plant input."""
        zz = np.exp(1j * w * self.dt)
        c = self.ctrl
        ny = self.C.shape[0]
        Py = _freq(self.Ad, self.Bd, self.C, self.D, zz)                 # (len, ny)
        Ky = _freq(c.Ac, c.Bc[:, 1:1 + ny], c.Cc, c.Dc[:, 1:1 + ny], zz)  # (len, ny) (1 output)
        return -np.sum(Ky * Py, axis=1)

    def closed_freq(self, w: np.ndarray) -> np.ndarray:
        A, B, C, D = self.closed_loop_ss()
        return _freq(A, B, C, D, np.exp(1j * w * self.dt))[:, 0]

    def plant_freq(self, w: np.ndarray) -> np.ndarray:
        r = self.out_row
        return self.sign * _freq(self.A, self.B, self.C[r:r + 1], self.D[r:r + 1], 1j * w)[:, 0]

    def closed_loop_zpk(self):
        return ss_zpk(*self.closed_loop_ss())

    def step(self, t_end: float, size: float = 1.0):
        A, B, C, D = self.closed_loop_ss()
        n = int(round(t_end / self.dt))
        _, y, _ = signal.dlsim((A, B, C, D, self.dt), np.full(n + 1, size))
        return np.arange(n + 1) * self.dt, y[:, 0]


def _freq(A, B, C, D, pts) -> np.ndarray:
    """C (pI - A)^-1 B + D at each point p: (len(pts), n_out) for one input column... or the sum over inputs."""
    A = np.atleast_2d(A)
    n = A.shape[0]
    out = np.zeros((len(pts), C.shape[0] if B.shape[1] == 1 else B.shape[1]), dtype=complex)
    eye = np.eye(n)
    for k, p in enumerate(pts):
        if n:
            X = np.linalg.solve(p * eye - A, B.astype(complex))
            G = C @ X + D
        else:
            G = D.astype(complex)
        out[k] = G[:, 0] if B.shape[1] == 1 else G[0, :]
    return out


def _orth(M: np.ndarray, tol: float) -> np.ndarray:
    if M.size == 0:
        return M
    u, sv, _ = np.linalg.svd(M, full_matrices=False)
    if not len(sv) or sv[0] == 0.0:
        return u[:, :0]
    return u[:, sv > tol * sv[0]]


def _reachable_basis(A: np.ndarray, B: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of the reachable subspace span[B, AB, A^2 B, ...] (grown one block at a time)."""
    n = A.shape[0]
    scale = max(1.0, float(np.max(np.abs(A))))
    Q = _orth(B, tol)
    for _ in range(n):
        grown = _orth(np.hstack([Q, (A / scale) @ Q]), tol)
        if grown.shape[1] == Q.shape[1]:
            break
        Q = grown
    return Q


def minreal_ss(A, B, C, D, tol: float = 1e-8):
    """Minimal realisation of (A, B, C, D): balance, keep the reachable then the observable part."""
    from scipy.linalg import matrix_balance

    A = np.atleast_2d(np.asarray(A, dtype=float))
    if A.shape[0] == 0:
        return A, B, C, D
    Ab, Tb = matrix_balance(A, permute=False)
    Ti = np.linalg.inv(Tb)
    Bb, Cb = Ti @ B, C @ Tb
    Q = _reachable_basis(Ab, Bb, tol)
    A1, B1, C1 = Q.T @ Ab @ Q, Q.T @ Bb, Cb @ Q
    O = _reachable_basis(A1.T, C1.T, tol)
    return O.T @ A1 @ O, O.T @ B1, C1 @ O, np.asarray(D, dtype=float)


def ss_zpk(A, B, C, D):
    """Zeros, poles, gain of a SISO state space, after a minimal realisation."""
    from scipy.linalg import eigvals

    A, B, C, D = minreal_ss(A, B, C, D)
    n = A.shape[0]
    if n == 0:
        return np.array([]), np.array([]), float(np.asarray(D).item())
    p = np.linalg.eigvals(A)
    # invariant zeros: finite generalised eigenvalues of the Rosenbrock pencil
    M = np.block([[A, B], [C, np.atleast_2d(D)]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    with np.errstate(all="ignore"):
        zz = eigvals(M, N)
    scale = max(1.0, float(np.max(np.abs(p))))
    z = np.array([v for v in zz if np.isfinite(v) and abs(v) < 100.0 * scale])  # the rest: numerical infinity
    # the gain from the response at a point away from poles and zeros
    s0 = 1j * 0.37 * scale + 0.1 * scale
    g = (C @ np.linalg.solve(s0 * np.eye(n) - A, B) + D).item()
    k = g * np.prod(s0 - p) / (np.prod(s0 - z) if len(z) else 1.0)
    return minreal_zpk(z, p, float(np.real(k)))


def minreal_zpk(z, p, k, tol: float = 1e-5):
    """Cancel zero/pole pairs closer than tol (relative to their size) - the modes an input or output
    of one axis does not touch (the other axes, the other rotors)."""
    z, p = list(np.atleast_1d(z)), list(np.atleast_1d(p))
    z = [v for v in z if np.isfinite(v)]
    out_z = []
    for zi in z:
        best = None
        for j, pj in enumerate(p):
            if abs(zi - pj) <= tol * max(1.0, abs(pj)):
                if best is None or abs(zi - pj) < abs(zi - p[best]):
                    best = j
        if best is None:
            out_z.append(zi)
        else:
            p.pop(best)
    return np.array(out_z), np.array(p), float(np.real(k))


def build_loop(af: Airframe, axis: str, controller: str = "pid", params: dict | None = None,
               lp: LinearPlant | None = None) -> AxisLoop:
    if axis not in LINEAR_AXES:
        raise ValueError(f"linear analysis covers {', '.join(LINEAR_AXES)} (not {axis!r})")
    reg = firmware_params(af, controller, params)
    lp = lp or linearise_plant(af, reg)
    if axis == "z":
        ctrl = linearise_z_controller(reg, lp.hover)
        iz, ivz = lp.index("z"), lp.index("vz")
        rows = np.zeros((3, lp.A.shape[0]))
        rows[0, iz] = 1.0
        rows[1, ivz] = 1.0
        rows[2] = lp.A[ivz]
        D = np.zeros((3, 1))
        D[2, 0] = lp.B[ivz, 3]
        return AxisLoop(axis, lp, ctrl, lp.A, lp.B[:, 3:4], rows, D, 0, -1.0)
    j = _AXIS_IDX[axis]
    ctrl = linearise_attitude_controller(reg, axis, lp.hover)
    rows = np.zeros((2, lp.A.shape[0]))
    rows[0, lp.index(axis)] = 1.0
    rows[1, lp.index(("p", "q", "r")[j])] = 1.0
    return AxisLoop(axis, lp, ctrl, lp.A, lp.B[:, j:j + 1], rows, np.zeros((2, 1)), 0, 1.0)


# ================================================================================ margins
def margins(w: np.ndarray, L: np.ndarray) -> dict:
    """Gain / phase margins of a loop gain sampled on an increasing frequency grid.

    pm_deg: the smallest phase margin over the gain crossovers (|L| = 1), at w_gc;
    gm_db: the smallest gain (increase) margin over the phase crossovers (phase = -180 deg mod 360) with |L| < 1;
    gm_low_db: the gain reduction margin at crossovers with |L| > 1 (conditionally stable loops, negative dB).
    """
    mag = np.abs(L)
    ph = np.degrees(np.unwrap(np.angle(L)))
    out = {"pm_deg": math.inf, "w_gc_rad_s": math.nan, "gm_db": math.inf, "w_pc_rad_s": math.nan,
           "gm_low_db": -math.inf, "w_pc_low_rad_s": math.nan}
    lm = np.log(mag)
    for k in np.nonzero(np.sign(lm[:-1]) != np.sign(lm[1:]))[0]:
        f = lm[k] / (lm[k] - lm[k + 1])
        wc = math.exp(math.log(w[k]) + f * (math.log(w[k + 1]) - math.log(w[k])))
        phc = ph[k] + f * (ph[k + 1] - ph[k])
        pm = (phc + 180.0 + 180.0) % 360.0 - 180.0
        if pm < out["pm_deg"]:
            out["pm_deg"], out["w_gc_rad_s"] = float(pm), wc
    # phase crossings of -180 + 360 n
    shifted = (ph + 180.0) / 360.0
    cell = np.floor(shifted)
    for k in np.nonzero(cell[:-1] != cell[1:])[0]:
        level = max(cell[k], cell[k + 1])
        f = (level - shifted[k]) / (shifted[k + 1] - shifted[k])
        wc = math.exp(math.log(w[k]) + f * (math.log(w[k + 1]) - math.log(w[k])))
        mc = math.exp(lm[k] + f * (lm[k + 1] - lm[k]))
        g = -20.0 * math.log10(mc)
        if mc < 1.0 and g < out["gm_db"]:
            out["gm_db"], out["w_pc_rad_s"] = g, wc
        elif mc >= 1.0 and g > out["gm_low_db"]:
            out["gm_low_db"], out["w_pc_low_rad_s"] = g, wc
    return out


def bandwidth(w: np.ndarray, T: np.ndarray) -> float:
    """First frequency where |T| falls 3 dB below |T| at the lowest grid frequency (rad/s); NaN if never."""
    mag = np.abs(T)
    lim = mag[0] / math.sqrt(2.0)
    idx = np.nonzero(mag < lim)[0]
    if not len(idx):
        return math.nan
    k = int(idx[0])
    if k == 0:
        return float(w[0])
    f = (mag[k - 1] - lim) / (mag[k - 1] - mag[k])
    return float(math.exp(math.log(w[k - 1]) + f * (math.log(w[k]) - math.log(w[k - 1]))))


def frequency_grid(dt: float, n: int = 1500, w_min: float = 0.01) -> np.ndarray:
    return np.logspace(math.log10(w_min), math.log10(0.999 * math.pi / dt), n)


def analyse_axis(af: Airframe, axis: str, controller: str = "pid", params: dict | None = None,
                 lp: LinearPlant | None = None) -> dict:
    """Everything `fcuemu analyze linear` reports for one axis and controller."""
    loop = build_loop(af, axis, controller, params, lp)
    w = frequency_grid(loop.dt)
    L = loop.loop_freq(w)
    T = loop.closed_freq(w)
    m = margins(w, L)
    zp, pp, kp = loop.plant_tf()
    zc, pc, kc = loop.closed_loop_zpk()
    s_eq = np.log(pc.astype(complex)) / loop.dt
    return {"axis": axis, "controller": controller, "loop": loop, "w": w, "L": L, "T": T, **m,
            "bandwidth_rad_s": bandwidth(w, T), "plant_zeros": zp, "plant_poles": pp, "plant_gain": kp,
            "cl_zeros_z": zc, "cl_poles_z": pc, "cl_poles_s": s_eq, "dt": loop.dt,
            "controller_states": loop.ctrl.states}


def analytic_plant(af: Airframe, axis: str, lp: LinearPlant) -> tuple:
    """The textbook hover model (zeros, poles, gain) of an axis, normalised input: seed 001's Gr/Gp
    (1 / (I s^2)) and Gz (k / s^2), with the motor lag 1 / (tau s + 1) and linear drag A / m (z)."""
    chain = ControlChain(firmware_params(af))
    alloc = chain.mixer.alloc
    tau = af.motor_tau_s
    if axis == "z":
        drag = af.drag_linear_kg_s[2] / af.mass_kg if (af.effects.drag and any(af.drag_linear_kg_s)) else 0.0
        k = alloc.thrust_per_unit / af.mass_kg / tau
        return np.array([]), np.array([0.0, -drag, -1.0 / tau]), k
    j = _AXIS_IDX[axis]
    inertia = af.inertia_kg_m2[j]
    k = alloc.torque_per_unit[j] / inertia / tau
    del lp
    return np.array([]), np.array([0.0, 0.0, -1.0 / tau]), k


def replace_airframe_motor(af: Airframe, motor_model: str) -> Airframe:
    return dataclasses.replace(af, motor_model=motor_model)
