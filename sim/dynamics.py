"""Rigid-body quadcopter dynamics: x_dot = f(x, u, airframe, env). Pure, no I/O, plain floats.

State x (17 floats, index constants below):
  pos_ned (m), vel_ned (m/s), q_wxyz (body -> world, scalar first), rates_frd (rad/s), rotor_w (rad/s)
Input u: rotor speed commands w_cmd (rad/s, 4, PX4 motor order, already clamped by sim.motors).
Environment: gravity (m/s^2, +down in NED) and the air's velocity (wind, NED m/s).

Sign derivations (world NED, body FRD, z down):
- Thrust. Rotor i pushes T_i = kt_i w_i^2 along body -z at r_i = (x_i, y_i, z_i). Its moment is
  r_i x (0, 0, -T_i) = (-y_i T_i, +x_i T_i, 0): a rotor on the right (y > 0) rolls the body left
  (negative roll), one in front (x > 0) pitches the nose up (positive pitch). z_i drops out.
- Reaction (yaw) torque. A rotor spinning counter-clockwise seen from above (spin = +1, PX4 KM > 0)
  has its angular velocity along -z (up). Air drag on the blades opposes that spin; the motor that
  keeps it turning pushes back on the body with the opposite torque, i.e. about +z (down): the body
  turns clockwise seen from above, which is positive yaw in NED. So tau_z = sum spin_i kq_i w_i^2.
- Gyroscopic torque. The rotors' angular momentum in body axes is h = J_r sum(-spin_i w_i) e_z
  (CCW-from-above rotors spin about -z). Euler's equation for body plus spinning rotors,
  I w_dot + w x (I w + h) = tau, gives the extra torque -w x h = (-q h_z, +p h_z, 0).
  (The rotor-acceleration torque -dh/dt is not modelled, as in Luukkonen's eq. 7.)
- Drag. F = -A v_air - C |v_air| v_air with v_air = v - wind, per body axis (A, C diagonal).
  Seeds 001/002 apply A in world axes; for isotropic A (all stock airframes) both are identical,
  and then the cheaper world-axes form is used.
- Quaternion kinematics: q_dot = 1/2 q (x) (0, p, q, r) with body rates in FRD.
- Motors: w_dot = (w_cmd - w) / tau (motor_lag on); with motor_lag off the rotor speed *is* the
  command: forces use w_cmd and w_dot = 0. With the airframe's DC motor model (sim.motors) the
  armature currents are extra state the plant keeps (`derivatives(..., i_arm=...)`).
- External torque (a disturbance, body FRD, N m, `Model(..., external_torque_nm=...)`): added
  to tau, e.g. a centre-of-gravity offset or a damaged prop.

Translational: v_dot = R(q) F_body / m + (0, 0, g). Rotational: w_dot = I^-1 (tau - w x I w - w x h).
"""

from __future__ import annotations

import math

from .airframe import Airframe

PX, PY, PZ, VX, VY, VZ, QW, QX, QY, QZ, P, Q, R, W1, W2, W3, W4 = range(17)
N_STATE = 17
POS = slice(PX, PZ + 1)
VEL = slice(VX, VZ + 1)
QUAT = slice(QW, QZ + 1)
RATES = slice(P, R + 1)
ROTORS = slice(W1, W4 + 1)
STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r", "w1", "w2", "w3", "w4")

G0 = 9.80665  # standard gravity, m/s^2


class Model:
    """Constants of the equations of motion, precomputed from an airframe (immutable once built).

    efficiency: per-rotor thrust/torque factor (1 = healthy), the motor<i>_efficiency fault.
    `rates` is the kernel: rates(vx, vy, vz, qw, qx, qy, qz, p, q, r, w1..w4, wind_n, wind_e, wind_d)
    -> (ax, ay, az, qw_dot, qx_dot, qy_dot, qz_dot, p_dot, q_dot, r_dot) with w the rotor speeds
    acting on the body (the state, or the command when motor_lag is off).
    """

    def __init__(self, airframe: Airframe, gravity_m_s2: float = G0,
                 efficiency: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0),
                 external_torque_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)):
        af = airframe
        eff = af.effects
        self.airframe = af
        self.gravity_m_s2 = float(gravity_m_s2)
        self.efficiency = tuple(float(e) for e in efficiency)
        self.external_torque_nm = tuple(float(t) for t in external_torque_nm)
        self.mass_kg = af.mass_kg
        self.inertia_kg_m2 = af.inertia_kg_m2
        self.kt = tuple(r.kt_n_per_rad2_s2 * e for r, e in zip(af.rotors, self.efficiency))
        self.kq = tuple(r.kq_nm_per_rad2_s2 * e for r, e in zip(af.rotors, self.efficiency))
        # Ideal motors (model "ideal", or the lag effect off): the rotor speed is the command.
        self.motor_lag = eff.motor_lag and af.motor_model != "ideal"
        self.motor_tau_s = af.motor_tau_s
        # DC motor (sim.motors): only with the lag effect on (off = ideal motors, whatever the model).
        self.dc = af.dc_motor if (self.motor_lag and af.motor_model == "dc") else None
        self.dc_supply_v = tuple(af.dc_motor.supply_v(r.kq_nm_per_rad2_s2, af.omega_max_rad_s)
                                 for r in af.rotors) if self.dc is not None else ()
        self.omega_min_rad_s = af.omega_min_rad_s
        self.omega_max_rad_s = af.omega_max_rad_s
        self.drag = eff.drag and any(af.drag_linear_kg_s)
        self.quadratic_drag = eff.quadratic_drag and any(af.drag_quadratic_kg_m)
        self.gyroscopic = eff.gyroscopic and af.rotor_inertia_kg_m2 > 0
        lin = af.drag_linear_kg_s if self.drag else (0.0, 0.0, 0.0)
        quad = af.drag_quadratic_kg_m if self.quadratic_drag else (0.0, 0.0, 0.0)
        self.drag_linear_kg_s = lin
        self.drag_quadratic_kg_m = quad
        self.isotropic_drag = lin[0] == lin[1] == lin[2] and quad[0] == quad[1] == quad[2]
        self.rates = _make_rates(self)


def _make_rates(m: Model):
    """Build the flat-float kernel for one model (constants bound as closure cells)."""
    af = m.airframe
    ixx, iyy, izz = af.inertia_kg_m2
    mi = 1.0 / af.mass_kg
    g = m.gravity_m_s2
    t1, t2, t3, t4 = (k * mi for k in m.kt)  # thrust / mass per w^2
    rot = af.rotors
    # Roll, pitch, yaw angular acceleration per w^2 (see the module docstring for the signs).
    rx1, rx2, rx3, rx4 = (-r.y_m * k / ixx for r, k in zip(rot, m.kt))
    ry1, ry2, ry3, ry4 = (r.x_m * k / iyy for r, k in zip(rot, m.kt))
    rz1, rz2, rz3, rz4 = (r.spin * k / izz for r, k in zip(rot, m.kq))
    cyz, czx, cxy = (iyy - izz) / ixx, (izz - ixx) / iyy, (ixx - iyy) / izz
    jr = af.rotor_inertia_kg_m2 if m.gyroscopic else 0.0
    # h_z = jr sum(-spin_i w_i); p_dot gets -q h_z / Ixx, q_dot gets +p h_z / Iyy.
    hx1, hx2, hx3, hx4 = (-r.spin * jr / ixx for r in rot)
    hy1, hy2, hy3, hy4 = (-r.spin * jr / iyy for r in rot)
    gyro = m.gyroscopic
    drag = m.drag or m.quadratic_drag
    iso = m.isotropic_drag
    quad = m.quadratic_drag
    ax_, ay_, az_ = (a * mi for a in m.drag_linear_kg_s)
    cx_, cy_, cz_ = (c * mi for c in m.drag_quadratic_kg_m)
    ext = any(m.external_torque_nm)
    ex_, ey_, ez_ = (t / i for t, i in zip(m.external_torque_nm, af.inertia_kg_m2))

    def rates(vx, vy, vz, qw, qx, qy, qz, p, q, r, w1, w2, w3, w4, wn, we, wd):
        s1 = w1 * w1
        s2 = w2 * w2
        s3 = w3 * w3
        s4 = w4 * w4
        t = t1 * s1 + t2 * s2 + t3 * s3 + t4 * s4
        # Third column of R(q) (body z in world axes): the thrust direction is its negative.
        r02 = 2.0 * (qx * qz + qw * qy)
        r12 = 2.0 * (qy * qz - qw * qx)
        r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
        ax = -t * r02
        ay = -t * r12
        az = g - t * r22
        if drag:
            un = vx - wn
            ue = vy - we
            ud = vz - wd
            if iso:  # A, C scalar: the drag is the same in world axes
                k = ax_
                if quad:
                    k += cx_ * math.sqrt(un * un + ue * ue + ud * ud)
                ax -= k * un
                ay -= k * ue
                az -= k * ud
            else:  # per body axis: v_b = R^T v_air, F_b = -(A + C |v|) v_b, back with R
                r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
                r01 = 2.0 * (qx * qy - qw * qz)
                r10 = 2.0 * (qx * qy + qw * qz)
                r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
                r20 = 2.0 * (qx * qz - qw * qy)
                r21 = 2.0 * (qy * qz + qw * qx)
                bx = r00 * un + r10 * ue + r20 * ud
                by = r01 * un + r11 * ue + r21 * ud
                bz = r02 * un + r12 * ue + r22 * ud
                sp = math.sqrt(bx * bx + by * by + bz * bz) if quad else 0.0
                fx = -(ax_ + cx_ * sp) * bx
                fy = -(ay_ + cy_ * sp) * by
                fz = -(az_ + cz_ * sp) * bz
                ax += r00 * fx + r01 * fy + r02 * fz
                ay += r10 * fx + r11 * fy + r12 * fz
                az += r20 * fx + r21 * fy + r22 * fz
        dp = rx1 * s1 + rx2 * s2 + rx3 * s3 + rx4 * s4 + cyz * q * r
        dq = ry1 * s1 + ry2 * s2 + ry3 * s3 + ry4 * s4 + czx * r * p
        dr = rz1 * s1 + rz2 * s2 + rz3 * s3 + rz4 * s4 + cxy * p * q
        if gyro:
            dp -= q * (hx1 * w1 + hx2 * w2 + hx3 * w3 + hx4 * w4)
            dq += p * (hy1 * w1 + hy2 * w2 + hy3 * w3 + hy4 * w4)
        if ext:
            dp += ex_
            dq += ey_
            dr += ez_
        return (ax, ay, az,
                -0.5 * (qx * p + qy * q + qz * r),
                0.5 * (qw * p + qy * r - qz * q),
                0.5 * (qw * q + qz * p - qx * r),
                0.5 * (qw * r + qx * q - qy * p),
                dp, dq, dr)

    return rates


def derivatives(x, w_cmd, model: Model, wind_ned_m_s=(0.0, 0.0, 0.0), i_arm=None) -> list[float]:
    """x_dot (17 floats) for state x, rotor speed commands w_cmd (rad/s), wind (NED m/s). Pure.

    DC motor model: i_arm are the armature currents (A); None = quasi-static, (V - Ke w) / R.
    Their own rates are `dc_current_rates`."""
    c1, c2, c3, c4 = w_cmd
    if model.dc is not None:
        dc = model.dc
        w1, w2, w3, w4 = x[W1], x[W2], x[W3], x[W4]
        ws = (w1, w2, w3, w4)
        volts = dc_volts(w_cmd, model)
        cur = i_arm if i_arm is not None else [(v - dc.ke_v_s_per_rad * w) / dc.resistance_ohm for v, w in zip(volts, ws)]
        j = model.airframe.rotor_inertia_kg_m2
        dw = [(dc.kt_nm_per_a * i - k * w * abs(w) - dc.friction_nm_s_per_rad * w) / j
              for i, w, k in zip(cur, ws, model.kq)]
    elif model.motor_lag:
        w1, w2, w3, w4 = x[W1], x[W2], x[W3], x[W4]
        k = 1.0 / model.motor_tau_s
        dw = [(c1 - w1) * k, (c2 - w2) * k, (c3 - w3) * k, (c4 - w4) * k]
    else:
        w1, w2, w3, w4 = c1, c2, c3, c4
        dw = [0.0, 0.0, 0.0, 0.0]
    wn, we, wd = wind_ned_m_s
    body = model.rates(x[VX], x[VY], x[VZ], x[QW], x[QX], x[QY], x[QZ], x[P], x[Q], x[R],
                       w1, w2, w3, w4, wn, we, wd)
    return [x[VX], x[VY], x[VZ], *body, *dw]


def dc_volts(w_cmd, model: Model) -> tuple:
    """Armature voltages of the DC motor model for speed commands w_cmd: V_max_i w_cmd_i / w_max."""
    wm = model.omega_max_rad_s
    return tuple(v * c / wm for v, c in zip(model.dc_supply_v, w_cmd))


def dc_current_rates(x, w_cmd, model: Model, i_arm) -> list[float]:
    """d i_arm / dt (A/s) of the DC motor model: (V - R i - Ke w) / L."""
    dc = model.dc
    return [(v - dc.resistance_ohm * i - dc.ke_v_s_per_rad * w) / dc.inductance_h
            for v, i, w in zip(dc_volts(w_cmd, model), i_arm, x[W1:W4 + 1])]


def f(t, x, u, params) -> list[float]:
    """python-control / scipy style: f(t, x, u, (model, wind_ned_m_s)). t is unused (autonomous)."""
    model, wind = params
    return derivatives(x, u, model, wind)


def specific_force_frd(x, model: Model, wind_ned_m_s=(0.0, 0.0, 0.0), w_cmd=None) -> tuple[float, float, float]:
    """What an ideal accelerometer reads in flight: (thrust + drag) / m in body FRD (m/s^2).

    Equals R^T (v_dot - g). On the ground the contact force adds to this; `sim.plant` handles it.
    w_cmd is used instead of the rotor state when motor_lag is off.
    """
    ws = x[W1:W4 + 1] if (model.motor_lag or w_cmd is None) else w_cmd
    wn, we, wd = wind_ned_m_s
    a = model.rates(x[VX], x[VY], x[VZ], x[QW], x[QX], x[QY], x[QZ], x[P], x[Q], x[R], *ws, wn, we, wd)
    return world_to_body(x[QW], x[QX], x[QY], x[QZ], a[0], a[1], a[2] - model.gravity_m_s2)


def body_to_world(qw, qx, qy, qz, bx, by, bz) -> tuple[float, float, float]:
    """R(q) b for a unit quaternion (body FRD -> world NED)."""
    return ((1.0 - 2.0 * (qy * qy + qz * qz)) * bx + 2.0 * (qx * qy - qw * qz) * by + 2.0 * (qx * qz + qw * qy) * bz,
            2.0 * (qx * qy + qw * qz) * bx + (1.0 - 2.0 * (qx * qx + qz * qz)) * by + 2.0 * (qy * qz - qw * qx) * bz,
            2.0 * (qx * qz - qw * qy) * bx + 2.0 * (qy * qz + qw * qx) * by + (1.0 - 2.0 * (qx * qx + qy * qy)) * bz)


def world_to_body(qw, qx, qy, qz, nx, ny, nz) -> tuple[float, float, float]:
    """R(q)^T n for a unit quaternion (world NED -> body FRD)."""
    return ((1.0 - 2.0 * (qy * qy + qz * qz)) * nx + 2.0 * (qx * qy + qw * qz) * ny + 2.0 * (qx * qz - qw * qy) * nz,
            2.0 * (qx * qy - qw * qz) * nx + (1.0 - 2.0 * (qx * qx + qz * qz)) * ny + 2.0 * (qy * qz + qw * qx) * nz,
            2.0 * (qx * qz + qw * qy) * nx + 2.0 * (qy * qz - qw * qx) * ny + (1.0 - 2.0 * (qx * qx + qy * qy)) * nz)


def euler_from_quat(qw, qx, qy, qz) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in rad, aerospace Z-Y-X sequence, from a body -> world quaternion."""
    roll = math.atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy))
    s = 2.0 * (qw * qy - qz * qx)
    pitch = math.asin(1.0 if s > 1.0 else (-1.0 if s < -1.0 else s))
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return roll, pitch, yaw


def quat_from_euler(roll, pitch, yaw) -> tuple[float, float, float, float]:
    """Body -> world quaternion (w, x, y, z) from Z-Y-X Euler angles in rad."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def rest_state(pos_ned_m=(0.0, 0.0, 0.0), yaw_rad: float = 0.0, rotor_w=(0.0, 0.0, 0.0, 0.0)) -> list[float]:
    """A state at rest: given position and heading, level, no motion."""
    return [*map(float, pos_ned_m), 0.0, 0.0, 0.0, *quat_from_euler(0.0, 0.0, yaw_rad), 0.0, 0.0, 0.0,
            *map(float, rotor_w)]
