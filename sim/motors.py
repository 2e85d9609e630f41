"""Motor commands, shaft power and the motor models. Pure functions of floats.

PX4's HIL_ACTUATOR_CONTROLS carry normalised motor outputs u in [0, 1] (0 while disarmed). The
plant maps them linearly to a commanded rotor speed, w_cmd = clamp(u w_max, w_min, w_max) when
armed and u > 0, else 0 (a NaN output reads as 0). What the rotor does with w_cmd is the
airframe's motor model (`[motors] model`):

* "lag" (the default): w follows w_cmd with the first-order lag motor_tau_s of sim.dynamics.
  Thrust is then quadratic in u (PX4's THR_MDL_FAC = 1 case).
* "dc": seed 001's voltage-controlled DC motor ("Innovation" section: four separately excited DC
  motors whose speed follows the armature voltage). The ESC applies V = V_max w_cmd / w_max
  (duty cycle times a regulated supply, seed 001's boost converter), and per rotor::

      L di/dt = V - R i - Ke w                 (armature: back-EMF Ke w, time constant L / R)
      J dw/dt = Kt i - kq w^2 - b w            (rotor + prop inertia J = rotors' J_r, prop load kq w^2)

  V_max = Ke w_max + R (kq w_max^2 + b w_max) / Kt is derived, not given: at full command the
  rotor settles at exactly omega_max, so the firmware's CA_ROTOR*_CT stays right at the top;
  in between, w(u) is slightly above u w_max (the load term), a thrust-model mismatch the
  firmware's integrators absorb, as on a real vehicle. A zero command is V = 0 (an ESC with
  active braking, "damped light"): the armature is shorted and back-EMF brakes the rotor.
  Integration (`dc_step`): exponential Rosenbrock-Euler on (i, w) - exact for the linear part,
  so the stiff armature (L / R ~ 0.3 ms) is stable at the 2 ms half steps of the plant's RK4.
* "ideal": no motor dynamics, the rotor speed is the command at once (what seed 000 and seed 002
  assume: their inputs are rotor speeds). The same as `[effects] motor_lag = false`.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass


@dataclass(frozen=True)
class DcMotorParams:
    """Armature constants of one DC motor (all rotors alike). SI: ohm, henry, V s/rad, N m/A, N m s/rad."""
    resistance_ohm: float
    inductance_h: float
    ke_v_s_per_rad: float
    kt_nm_per_a: float
    friction_nm_s_per_rad: float = 0.0

    def supply_v(self, kq: float, omega_max: float) -> float:
        """V_max: the voltage whose steady state is exactly omega_max with prop load kq w^2."""
        w = omega_max
        return self.ke_v_s_per_rad * w + self.resistance_ohm * (kq * w * w + self.friction_nm_s_per_rad * w) / self.kt_nm_per_a

    def steady_speed(self, volts: float, kq: float) -> float:
        """Steady rotor speed (rad/s) at a constant voltage: kq w^2 + (b + Ke Kt / R) w = Kt V / R."""
        r, ke, kt, b = self.resistance_ohm, self.ke_v_s_per_rad, self.kt_nm_per_a, self.friction_nm_s_per_rad
        lin = b + ke * kt / r
        rhs = kt * volts / r
        if rhs < 0.0:  # driven backwards: the same curve mirrored (load -kq w |w|)
            return -self.steady_speed(-volts, kq)
        if kq <= 0.0:
            return rhs / lin
        return 2.0 * rhs / (lin + math.sqrt(lin * lin + 4.0 * kq * rhs))  # the positive root, no cancellation

    def steady_current(self, w: float, kq: float) -> float:
        """Armature current (A) that carries the load at speed w."""
        return (kq * w * abs(w) + self.friction_nm_s_per_rad * w) / self.kt_nm_per_a

    def time_constants(self, w: float, kq: float, inertia: float) -> tuple[float, float]:
        """(electrical, mechanical) time constants (s) of the motor linearised at speed w: -1 / eigenvalues."""
        a = dc_jacobian(w, self, kq, inertia)
        tr = a[0][0] + a[1][1]
        det = a[0][0] * a[1][1] - a[0][1] * a[1][0]
        disc = cmath.sqrt(tr * tr - 4.0 * det)
        l1, l2 = (tr - disc) / 2.0, (tr + disc) / 2.0  # fast, slow
        return (-1.0 / l1.real, -1.0 / l2.real)


def dc_derivatives(i: float, w: float, volts: float, dc: DcMotorParams, kq: float, inertia: float) -> tuple[float, float]:
    """(di/dt, dw/dt) of one DC motor with prop load kq w |w|."""
    di = (volts - dc.resistance_ohm * i - dc.ke_v_s_per_rad * w) / dc.inductance_h
    dw = (dc.kt_nm_per_a * i - kq * w * abs(w) - dc.friction_nm_s_per_rad * w) / inertia
    return di, dw


def dc_jacobian(w: float, dc: DcMotorParams, kq: float, inertia: float) -> list[list[float]]:
    """d(di, dw)/d(i, w): constant apart from the prop load's 2 kq |w|."""
    return [[-dc.resistance_ohm / dc.inductance_h, -dc.ke_v_s_per_rad / dc.inductance_h],
            [dc.kt_nm_per_a / inertia, -(2.0 * kq * abs(w) + dc.friction_nm_s_per_rad) / inertia]]


def dc_step(i: float, w: float, volts: float, h: float, dc: DcMotorParams, kq: float, inertia: float) -> tuple[float, float]:
    """One exponential Rosenbrock-Euler step of h seconds: x1 = x0 + h phi1(h J) f(x0).

    Exact for the linear part (armature, back-EMF, friction); second order in the prop load."""
    fi, fw = dc_derivatives(i, w, volts, dc, kq, inertia)
    a = dc_jacobian(w, dc, kq, inertia)
    m00, m01, m10, m11 = a[0][0] * h, a[0][1] * h, a[1][0] * h, a[1][1] * h
    tr = m00 + m11
    det = m00 * m11 - m01 * m10
    disc = cmath.sqrt(tr * tr - 4.0 * det)
    l1, l2 = (tr + disc) / 2.0, (tr - disc) / 2.0
    if abs(l1 - l2) > 1e-9 * max(1.0, abs(l1)):
        p1, p2 = _phi1(l1), _phi1(l2)
        c1 = (p1 - p2) / (l1 - l2)        # phi1(M) = c0 I + c1 M (Sylvester, 2 x 2)
        c0 = p1 - c1 * l1
    else:
        c1 = _dphi1(l1)
        c0 = _phi1(l1) - c1 * l1
    c0, c1 = c0.real, c1.real
    di = c0 * fi + c1 * (m00 * fi + m01 * fw)
    dw = c0 * fw + c1 * (m10 * fi + m11 * fw)
    return i + h * di, w + h * dw


def _phi1(z: complex) -> complex:
    if abs(z) < 1e-5:
        return 1.0 + z / 2.0 + z * z / 6.0
    return (cmath.exp(z) - 1.0) / z


def _dphi1(z: complex) -> complex:
    if abs(z) < 1e-4:
        return 0.5 + z / 3.0
    return (cmath.exp(z) * (z - 1.0) + 1.0) / (z * z)


def commands_from_controls(controls, armed: bool, omega_min: float, omega_max: float) -> tuple:
    """Rotor speed commands (rad/s, 4) from normalised outputs u_i (PX4 motor order).

    controls may be longer (HIL_ACTUATOR_CONTROLS carries 16): the first 4 are the motors.
    """
    if len(controls) < 4:
        raise ValueError(f"expected 4 motor outputs, got {len(controls)}")
    if not armed:
        return (0.0, 0.0, 0.0, 0.0)
    out = []
    for u in controls[:4]:
        if u > 0.0:  # False for NaN
            w = u * omega_max
            out.append(omega_min if w < omega_min else (omega_max if w > omega_max else w))
        else:
            out.append(0.0)
    return tuple(out)


def clamp_speed_commands(w_rad_s, omega_max: float) -> tuple:
    """Direct rotor speed commands clamped to [0, omega_max] (NaN reads as 0)."""
    out = tuple(0.0 if not w > 0.0 else (omega_max if w > omega_max else float(w)) for w in w_rad_s)
    if len(out) != 4:
        raise ValueError(f"expected 4 rotor speeds, got {len(out)}")
    return out


def shaft_power_w(w, kq) -> float:
    """Aerodynamic (shaft) power of the rotors, sum kq_i w_i^3 (W)."""
    return sum(k * wi * wi * abs(wi) for k, wi in zip(kq, w))
