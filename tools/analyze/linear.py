"""Linear analysis at hover: one axis's loop closed, its margins, bandwidth and transfer functions.

Nothing here re-implements a control law. Three pieces are linearised numerically, each by central
differences of the code that flies:

* the plant (`linear_plant.py`): `sim.dynamics.derivatives` at hover (x_dot = f(x, w_cmd)), A (17 x 17)
  and B (17 x 4), then reduced to small-angle coordinates at the level attitude: (roll, pitch, yaw) =
  2 (qx, qy, qz), qw held (16 states; 20 with the DC motor model's armature currents);
* the plant input (`linear_plant.py`): the firmware's mixer (`ControlChain.mix`) and the plant's command
  map (`sim.motors.commands_from_controls`), from the normalised (roll, pitch, yaw torque, collective
  thrust) the controllers output to the rotor speed commands;
* the controller (`linear_controller.py`): one call of the firmware's attitude stage
  (`ControlChain.attitude`, 250 Hz) or position stage (`ControlChain.position`, 50 Hz) as a discrete map
  (state, reference, measurement) -> (state', output); its state is every `Pid` of the chain (integral,
  filtered derivative, previous measurement) or the position controller's velocity integral, restored
  before each evaluation. States no input reaches or that never reach the output are dropped
  (structural minimal realisation).

The loop is sampled as it runs in the firmware: the command is held over the control period (ZOH), the
controller sees the state at the sample (the estimator is taken as ideal - the MIL step responses include
it). Roll, pitch, yaw close at 250 Hz through the torque, z at 50 Hz through the collective thrust; the
horizontal axes (position -> attitude cascade, two rates) are not covered here.

Margins are those of the loop broken at the plant input (the normalised torque / thrust):
L(z) = -K_y(z) P_y(z); bandwidth is the -3 dB frequency of the closed loop from the setpoint. The
numerics (frequency responses, minimal realisation, margins, bandwidth) are in `lti.py`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from fcuemu.sim.airframe import Airframe

from .linear_controller import DiscreteController, linearise_attitude_controller, linearise_z_controller
from .linear_plant import AXIS_INDEX, LinearPlant, firmware_params, linearise_plant
from .lti import bandwidth, freq_response, frequency_grid, margins, ss_zpk

LINEAR_AXES = ("roll", "pitch", "yaw", "z")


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
        Py = freq_response(self.Ad, self.Bd, self.C, self.D, zz)                 # (len, ny)
        Ky = freq_response(c.Ac, c.Bc[:, 1:1 + ny], c.Cc, c.Dc[:, 1:1 + ny], zz)  # (len, ny) (1 output)
        return -np.sum(Ky * Py, axis=1)

    def closed_freq(self, w: np.ndarray) -> np.ndarray:
        A, B, C, D = self.closed_loop_ss()
        return freq_response(A, B, C, D, np.exp(1j * w * self.dt))[:, 0]

    def plant_freq(self, w: np.ndarray) -> np.ndarray:
        r = self.out_row
        return self.sign * freq_response(self.A, self.B, self.C[r:r + 1], self.D[r:r + 1], 1j * w)[:, 0]

    def closed_loop_zpk(self):
        return ss_zpk(*self.closed_loop_ss())

    def step(self, t_end: float, size: float = 1.0):
        A, B, C, D = self.closed_loop_ss()
        n = int(round(t_end / self.dt))
        _, y, _ = signal.dlsim((A, B, C, D, self.dt), np.full(n + 1, size))
        return np.arange(n + 1) * self.dt, y[:, 0]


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
    j = AXIS_INDEX[axis]
    ctrl = linearise_attitude_controller(reg, axis, lp.hover)
    rows = np.zeros((2, lp.A.shape[0]))
    rows[0, lp.index(axis)] = 1.0
    rows[1, lp.index(("p", "q", "r")[j])] = 1.0
    return AxisLoop(axis, lp, ctrl, lp.A, lp.B[:, j:j + 1], rows, np.zeros((2, 1)), 0, 1.0)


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
