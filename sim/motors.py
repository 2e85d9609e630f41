"""Motor commands and shaft power. Pure functions of floats.

PX4's HIL_ACTUATOR_CONTROLS carry normalised motor outputs u in [0, 1] (0 while disarmed). The
plant maps them linearly to a commanded rotor speed, w_cmd = clamp(u w_max, w_min, w_max) when
armed and u > 0, else 0 (a NaN output reads as 0); the rotor then follows w_cmd with the
first-order lag of sim.dynamics. Thrust is therefore quadratic in u (PX4's THR_MDL_FAC = 1 case).
"""

from __future__ import annotations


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
