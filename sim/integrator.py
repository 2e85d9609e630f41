"""Fixed-step RK4 for the plant, unrolled over flat floats (no per-stage lists).

The rigid body (velocity, attitude, rates; position follows from velocity) is integrated with
classic RK4 on `Model.rates`. The rotor speeds are a decoupled linear subsystem,
w_dot = (c - w) / tau with c held over the step, so their stage values are the exact solution
w(t) = c + (w0 - c) exp(-t / tau) at t = 0, h/2, h: the same f, no stiffness limit on tau / h, and
no overshoot past the command (w stays inside [w_min, w_max]). With motor_lag off the rotors
are at the command throughout. The quaternion is renormalised after each step.

With the DC motor model (sim.motors) the rotor subsystem, still decoupled from the body, is
(armature current, speed) per rotor, advanced by `sim.motors.dc_step` over two half steps to
give the stage speeds at h/2 and h; the step then takes the currents as a fifth argument, a
4-list it updates in place: step(x, c, h, wind, i_arm).
"""

from __future__ import annotations

import math

from .dynamics import Model


def make_rk4(model: Model):
    """step(x, c, h, wind) -> new state list: one RK4 step of h seconds with commands c (rad/s).

    DC motor model: step(x, c, h, wind, i_arm), i_arm (4 currents, A) updated in place."""
    rates = model.rates
    lag = model.motor_lag
    tau = model.motor_tau_s
    dc = model.dc
    if dc is not None:
        from .motors import dc_step

        supply = tuple(v / model.omega_max_rad_s for v in model.dc_supply_v)
        kq = model.kq
        jr = model.airframe.rotor_inertia_kg_m2

    def step(x, c, h, wind, i_arm=None):
        px, py, pz, vx, vy, vz, qw, qx, qy, qz, p, q, r, w1, w2, w3, w4 = x
        c1, c2, c3, c4 = c
        wn, we, wd = wind
        if dc is not None:
            hh = 0.5 * h
            mid, end = [], []
            for j, w in enumerate((w1, w2, w3, w4)):
                v = supply[j] * c[j]
                im, wm_ = dc_step(i_arm[j], w, v, hh, dc, kq[j], jr)
                ie, we_ = dc_step(im, wm_, v, hh, dc, kq[j], jr)
                i_arm[j] = ie
                mid.append(wm_)
                end.append(we_)
            m1, m2, m3, m4 = mid
            e1, e2, e3, e4 = end
        elif lag:
            eh = math.exp(-0.5 * h / tau)
            ef = eh * eh
            d1 = w1 - c1
            d2 = w2 - c2
            d3 = w3 - c3
            d4 = w4 - c4
            m1 = c1 + d1 * eh
            m2 = c2 + d2 * eh
            m3 = c3 + d3 * eh
            m4 = c4 + d4 * eh
            e1 = c1 + d1 * ef
            e2 = c2 + d2 * ef
            e3 = c3 + d3 * ef
            e4 = c4 + d4 * ef
        else:
            w1 = m1 = e1 = c1
            w2 = m2 = e2 = c2
            w3 = m3 = e3 = c3
            w4 = m4 = e4 = c4
        hh = 0.5 * h
        ax1, ay1, az1, dw1, dx1, dy1, dz1, dp1, dq1, dr1 = rates(
            vx, vy, vz, qw, qx, qy, qz, p, q, r, w1, w2, w3, w4, wn, we, wd)
        vx2 = vx + hh * ax1
        vy2 = vy + hh * ay1
        vz2 = vz + hh * az1
        ax2, ay2, az2, dw2, dx2, dy2, dz2, dp2, dq2, dr2 = rates(
            vx2, vy2, vz2, qw + hh * dw1, qx + hh * dx1, qy + hh * dy1, qz + hh * dz1,
            p + hh * dp1, q + hh * dq1, r + hh * dr1, m1, m2, m3, m4, wn, we, wd)
        vx3 = vx + hh * ax2
        vy3 = vy + hh * ay2
        vz3 = vz + hh * az2
        ax3, ay3, az3, dw3, dx3, dy3, dz3, dp3, dq3, dr3 = rates(
            vx3, vy3, vz3, qw + hh * dw2, qx + hh * dx2, qy + hh * dy2, qz + hh * dz2,
            p + hh * dp2, q + hh * dq2, r + hh * dr2, m1, m2, m3, m4, wn, we, wd)
        vx4 = vx + h * ax3
        vy4 = vy + h * ay3
        vz4 = vz + h * az3
        ax4, ay4, az4, dw4, dx4, dy4, dz4, dp4, dq4, dr4 = rates(
            vx4, vy4, vz4, qw + h * dw3, qx + h * dx3, qy + h * dy3, qz + h * dz3,
            p + h * dp3, q + h * dq3, r + h * dr3, e1, e2, e3, e4, wn, we, wd)
        h6 = h / 6.0
        qw += h6 * (dw1 + 2.0 * (dw2 + dw3) + dw4)
        qx += h6 * (dx1 + 2.0 * (dx2 + dx3) + dx4)
        qy += h6 * (dy1 + 2.0 * (dy2 + dy3) + dy4)
        qz += h6 * (dz1 + 2.0 * (dz2 + dz3) + dz4)
        n = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        return [px + h6 * (vx + 2.0 * (vx2 + vx3) + vx4),
                py + h6 * (vy + 2.0 * (vy2 + vy3) + vy4),
                pz + h6 * (vz + 2.0 * (vz2 + vz3) + vz4),
                vx + h6 * (ax1 + 2.0 * (ax2 + ax3) + ax4),
                vy + h6 * (ay1 + 2.0 * (ay2 + ay3) + ay4),
                vz + h6 * (az1 + 2.0 * (az2 + az3) + az4),
                qw * n, qx * n, qy * n, qz * n,
                p + h6 * (dp1 + 2.0 * (dp2 + dp3) + dp4),
                q + h6 * (dq1 + 2.0 * (dq2 + dq3) + dq4),
                r + h6 * (dr1 + 2.0 * (dr2 + dr3) + dr4),
                e1, e2, e3, e4]

    return step


def rk4_generic(fun, x, h):
    """One classic RK4 step of x_dot = fun(x) (lists of floats): a reference for tests and tools."""
    k1 = fun(x)
    k2 = fun([a + 0.5 * h * b for a, b in zip(x, k1)])
    k3 = fun([a + 0.5 * h * b for a, b in zip(x, k2)])
    k4 = fun([a + h * b for a, b in zip(x, k3)])
    return [a + h / 6.0 * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
