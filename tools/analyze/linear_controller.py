"""The firmware's control stages, linearised: one call as a discrete state-space map.

One call of the attitude stage (`ControlChain.attitude`, 250 Hz: the ATT_CTRL_MODE law, plus PX4's rate
PID in mode 0) for one axis, or of the position stage (`ControlChain.position`, 50 Hz) for z, as
(state, reference, measurement) -> (state', output), by central differences. The state is every `Pid`
of the chain (integral, filtered derivative, previous measurement) or the position controller's
velocity integral, restored before each evaluation; states no input reaches or that never reach the
output are dropped (structural minimal realisation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fcuemu.fcu.control.attitude import euler_to_quat
from fcuemu.fcu.control.chain import ControlChain
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.topics import NAN, AttitudeSetpoint, Estimate, TrajectorySetpoint

from .linear_plant import AXIS_INDEX, HoverPoint

FAST_DT = 1.0 / 250.0
SLOW_DT = 1.0 / 50.0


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
    j = AXIS_INDEX[axis]
    chain = ControlChain(params)
    chain.mix((0.0, 0.0, 0.0), hp.thrust0, True)  # the mixer's last outputs (backstepping's Omega_r)
    pids = list(chain.rate_ctrl.pids) + list(chain.euler_ctrl.pids) + list(chain.angle_ctrl.pids)
    names = tuple(f"{grp}[{k % 3}].{what}" for k, grp in enumerate(["rate"] * 3 + ["euler"] * 3 + ["angle"] * 3)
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
