"""Control allocation (PX4's ControlAllocator for a multirotor, airmode disabled).

Model (PX4's ``ActuatorEffectivenessRotors``, rotor axes along body -z): rotor i at
``(px, py)`` in body FRD with thrust ``T_i = CT_i * f_i``, where ``f_i`` in [0, 1] is its
*thrust fraction*, produces::

    roll  torque = -py_i * CT_i * f_i      [N m]
    pitch torque =  px_i * CT_i * f_i
    yaw   torque =  KM_i * CT_i * f_i      (KM > 0: rotor turns CCW seen from above)
    thrust       =  CT_i * f_i             [N, upwards]

These four rows are the physical effectiveness ``B`` (4 x n). Seed 003's thrust/torque
matrix (§6.5) is exactly ``B`` per w^2 for its X frame (d = 0.176777 m; its rotors 1..4 are
PX4's motors 4, 2, 3, 1), and seed 001's ``err2inputs`` is ``B^-1`` for its + frame (up to its
z-up axes and mirrored spins); both are checked in tests/fcu/control/test_mixer.py. The command sent to
the motor, ``u`` (HIL_ACTUATOR_CONTROLS), follows PX4's thrust model
``f = (1 - THR_MDL_FAC) * u + THR_MDL_FAC * u^2``; with THR_MDL_FAC = 1 (our default)
``f = u^2``, which is the plant's ``thrust = CT * u^2``.

Internal unit: PX4's *normalized* control. ``mix = pinv(B)`` (n x 4) has its columns
divided by PX4's scales (roll and pitch share ``sqrt(max(|col_r|^2, |col_p|^2) / (n/2))``,
yaw uses the column's max, thrust the mean |entry|), so that a normalized roll torque of
1 is about the full differential authority (X quad: +-0.707 on every motor; + quad:
+-1 on the two side motors) and a normalized collective thrust of 1 is every motor at
full thrust. The conversions are exported: ``torque_nm = torque_norm * torque_per_unit``
and ``thrust_n = thrust_norm * thrust_per_unit``; the seed attitude laws compute torque
in N m and divide by ``torque_per_unit`` (see ``physical_to_normalized``).

Desaturation (PX4 ``ControlAllocationSequentialDesaturation::mixAirmodeDisabled``):
roll + pitch + thrust are mixed; thrust may only be *reduced* to unsaturate; then roll,
then pitch are reduced; then yaw is added and reduced, with 15 % extra headroom above
the maximum, and finally thrust is reduced again. So roll/pitch have priority over
thrust and yaw comes last; thrust is never raised to make room (no airmode).

Bounds: [f(CA_MOT_IDLE), 1] in thrust fraction when armed (the idle command keeps the
motors turning, like PWM_MIN); all zeros when disarmed. After clipping, the allocated
control ``eff @ f`` is compared with the setpoint: the per-axis sign of the
unallocated torque gives the saturation flags the rate PIDs use for anti-windup.

All matrices are computed once per parameter change (``Allocation``); ``Mixer.mix`` is
plain float arithmetic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..params.defs.ca import ROTOR_PARAMS
from ..topics import AllocatorStatus

MINIMUM_YAW_MARGIN = 0.15
_SMALL = 1e-3   # PX4 zeroes normalized mix entries below this
_EPS = 1e-6
_NO_SAT = (False, False, False)
_NO_SAT4 = (0, 0, 0, 0)


class AllocationError(ValueError):
    """The geometry cannot be allocated (e.g. fewer than 4 independent rotors)."""


@dataclass(frozen=True, slots=True)
class Rotor:
    px: float
    py: float
    pz: float
    ct: float   # N at full command
    km: float   # m, + for CCW


@dataclass(frozen=True, slots=True)
class MixerConfig:
    rotors: tuple[Rotor, ...]
    idle_u: float = 0.05
    thr_mdl_fac: float = 1.0

    @classmethod
    def from_params(cls, params) -> "MixerConfig":
        n = int(params["CA_ROTOR_COUNT"])
        rotors = tuple(Rotor(*(params[name] for name in names)) for names in ROTOR_PARAMS[:n])
        return cls(rotors, params["CA_MOT_IDLE"], params["THR_MDL_FAC"])



# -- small dense linear algebra (build time only) ----------------------------------------------
def _inverse(m: list[list[float]]) -> list[list[float]]:
    """Gauss-Jordan inverse with partial pivoting; AllocationError if singular."""
    n = len(m)
    a = [list(row) + [1.0 if i == j else 0.0 for j in range(n)] for i, row in enumerate(m)]
    scale = max(abs(x) for row in m for x in row) or 1.0
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(a[r][c]))
        if abs(a[p][c]) < 1e-12 * scale:
            raise AllocationError("rotor geometry is singular: roll, pitch, yaw and thrust "
                                  "cannot be controlled independently")
        a[c], a[p] = a[p], a[c]
        piv = a[c][c]
        a[c] = [x / piv for x in a[c]]
        for r in range(n):
            if r != c and a[r][c] != 0.0:
                f = a[r][c]
                a[r] = [x - f * y for x, y in zip(a[r], a[c])]
    return [row[n:] for row in a]


def pinv_rows(b: list[list[float]]) -> list[list[float]]:
    """Moore-Penrose pseudo-inverse of a full-row-rank matrix b (m x n, m <= n): b^T (b b^T)^-1.

    All-zero rows (an axis no rotor acts on) get zero columns in the result."""
    m, n = len(b), len(b[0])
    live = [j for j in range(m) if any(abs(x) > 1e-12 for x in b[j])]
    bl = [b[j] for j in live]
    if len(bl) > n:
        raise AllocationError(f"{n} rotors cannot control {len(bl)} axes")
    bbt = [[sum(bl[r][k] * bl[c][k] for k in range(n)) for c in range(len(bl))] for r in range(len(bl))]
    inv = _inverse(bbt)
    out = [[0.0] * m for _ in range(n)]
    for i in range(n):
        for cj, j in enumerate(live):
            out[i][j] = sum(bl[r][i] * inv[r][cj] for r in range(len(bl)))
    return out


class Allocation:
    """The precomputed effectiveness, its normalized inverse and the unit conversions."""

    __slots__ = ("n", "B", "mix", "eff", "scale", "torque_per_unit", "thrust_per_unit",
                 "f_min", "thr_mdl_fac", "idle_u", "km_sign")

    def __init__(self, cfg: MixerConfig):
        rotors = cfg.rotors
        n = self.n = len(rotors)
        if n == 0:
            raise AllocationError("no rotors")
        if any(r.ct <= 0.0 for r in rotors):
            raise AllocationError("every rotor needs CT > 0")
        B = [[-r.py * r.ct for r in rotors],
             [r.px * r.ct for r in rotors],
             [r.km * r.ct for r in rotors],
             [r.ct for r in rotors]]
        self.B = B
        mix = pinv_rows(B)  # n x 4
        if any(all(abs(mix[i][j]) < 1e-12 for i in range(n)) for j in range(4)):
            raise AllocationError("rotor geometry leaves an axis uncontrolled (roll, pitch, yaw or thrust)")
        # PX4 normalization (ControlAllocationPseudoInverse::normalizeControlAllocationMatrix)
        rn = sum(mix[i][0] ** 2 for i in range(n))
        pn = sum(mix[i][1] ** 2 for i in range(n))
        s_rp = math.sqrt(max(rn, pn) / (n / 2.0))
        s_y = max(mix[i][2] for i in range(n))
        nz = [abs(mix[i][3]) for i in range(n) if abs(mix[i][3]) > 1e-9]
        s_t = sum(nz) / len(nz)
        s = (s_rp, s_rp, s_y, s_t)
        self.scale = s
        self.mix = [[0.0 if abs(v) < _SMALL else v for v in (mix[i][j] / s[j] for j in range(4))]
                    for i in range(n)]
        # normalized effectiveness: c_norm = eff @ f
        self.eff = [[s[j] * B[j][i] for i in range(n)] for j in range(4)]
        self.torque_per_unit = (1.0 / s[0], 1.0 / s[1], 1.0 / s[2])   # N m per normalized unit
        self.thrust_per_unit = 1.0 / s[3]                                # N per normalized unit
        fac = min(1.0, max(0.0, cfg.thr_mdl_fac))
        self.thr_mdl_fac = fac
        self.idle_u = cfg.idle_u
        self.f_min = (1.0 - fac) * cfg.idle_u + fac * cfg.idle_u * cfg.idle_u
        self.km_sign = tuple(1.0 if r.km > 0 else (-1.0 if r.km < 0 else 0.0) for r in rotors)

    # -- conversions -------------------------------------------------------------------------
    def physical_to_normalized(self, torque_nm, thrust_n: float | None = None):
        """(roll, pitch, yaw) N m -> normalized torque; thrust N -> normalized collective."""
        t = self.torque_per_unit
        tq = (torque_nm[0] / t[0], torque_nm[1] / t[1], torque_nm[2] / t[2])
        return tq if thrust_n is None else (tq, thrust_n / self.thrust_per_unit)

    def u_to_f(self, u: float) -> float:
        k = self.thr_mdl_fac
        return (1.0 - k) * u + k * u * u

    def f_to_u(self, f: float) -> float:
        k = self.thr_mdl_fac
        if f <= 0.0:
            return 0.0
        if k <= 0.0:
            return f
        if k >= 1.0:
            return math.sqrt(f)
        a = (1.0 - k) / (2.0 * k)
        return -a + math.sqrt(a * a + f / k)


def _gain4(v0, v1, v2, v3, s0, s1, s2, s3, lo, hi) -> float:
    """Mixer._gain for four actuators, unrolled."""
    k_min = 0.0
    k_max = 0.0
    for v, x in ((v0, s0), (v1, s1), (v2, s2), (v3, s3)):
        if x < lo:
            if v > 1e-7 or v < -1e-7:
                k = (lo - x) / v
            else:
                continue
        elif x > hi:
            if v > 1e-7 or v < -1e-7:
                k = (hi - x) / v
            else:
                continue
        else:
            continue
        if k < k_min:
            k_min = k
        if k > k_max:
            k_max = k
    return k_min + k_max


class Mixer:
    """Allocates a normalized (torque, collective thrust) setpoint to motor commands.

    After ``mix`` the status is in attributes: ``sat_pos``/``sat_neg`` (per axis),
    ``unallocated`` (roll, pitch, yaw, thrust; normalized), ``f`` (thrust fractions),
    ``actuator_sat`` (per motor +1/-1/0); ``status(time_us)`` packs them into a topic.
    """

    __slots__ = ("alloc", "_mr", "_mp", "_my", "_mt", "_eff", "_n", "_lo", "_sqrt_model", "f", "u",
                 "sat_pos", "sat_neg", "unallocated", "actuator_sat", "_sp")

    def __init__(self, alloc: Allocation | MixerConfig):
        self.set_allocation(alloc)

    def set_allocation(self, alloc: Allocation | MixerConfig) -> None:
        if isinstance(alloc, MixerConfig):
            alloc = Allocation(alloc)
        self.alloc = alloc
        n = self._n = alloc.n
        self._mr = tuple(alloc.mix[i][0] for i in range(n))
        self._mp = tuple(alloc.mix[i][1] for i in range(n))
        self._my = tuple(alloc.mix[i][2] for i in range(n))
        self._mt = tuple(alloc.mix[i][3] for i in range(n))
        self._eff = tuple(tuple(row) for row in alloc.eff)
        self._lo = alloc.f_min
        self._sqrt_model = alloc.thr_mdl_fac >= 1.0
        self.f = (0.0,) * n
        self.u = (0.0,) * n
        self.sat_pos = (False, False, False)
        self.sat_neg = (False, False, False)
        self.unallocated = (0.0, 0.0, 0.0, 0.0)
        self.actuator_sat = (0,) * n
        self._sp = (0.0, 0.0, 0.0, 0.0)

    @staticmethod
    def _gain(vec, sp, lo, hi) -> float:
        k_min = 0.0
        k_max = 0.0
        for i in range(len(sp)):
            v = vec[i]
            if -1e-7 < v < 1e-7:
                continue
            s = sp[i]
            if s < lo:
                k = (lo - s) / v
            elif s > hi:
                k = (hi - s) / v
            else:
                continue
            if k < k_min:
                k_min = k
            if k > k_max:
                k_max = k
        return k_min + k_max

    def _desat(self, sp, vec, lo, hi, reduce_only=False):
        g = self._gain(vec, sp, lo, hi)
        if reduce_only and g > 0.0:   # thrust column is positive: g > 0 would raise thrust
            return
        if g != 0.0:
            for i in range(len(sp)):
                sp[i] += g * vec[i]
        g = 0.5 * self._gain(vec, sp, lo, hi)
        if g != 0.0:
            for i in range(len(sp)):
                sp[i] += g * vec[i]

    def mix(self, roll: float, pitch: float, yaw: float, thrust: float, armed: bool = True):
        """Normalized torque (roll, pitch, yaw) and collective thrust (0..1) -> motor commands u."""
        self._sp = (roll, pitch, yaw, thrust)
        if not armed:
            n = self._n
            self.f = self.u = (0.0,) * n
            self.sat_pos = self.sat_neg = _NO_SAT
            self.unallocated = (0.0, 0.0, 0.0, 0.0)
            self.actuator_sat = (0,) * n
            return self.u
        if self._n == 4:
            return self._mix4(roll, pitch, yaw, thrust)
        return self._mix_n(roll, pitch, yaw, thrust)

    def _mix4(self, roll, pitch, yaw, thrust):
        """The same as _mix_n, unrolled for four rotors (the per-step path)."""
        mr, mp, my, mt = self._mr, self._mp, self._my, self._mt
        lo = self._lo
        s0 = mr[0] * roll + mp[0] * pitch + mt[0] * thrust
        s1 = mr[1] * roll + mp[1] * pitch + mt[1] * thrust
        s2 = mr[2] * roll + mp[2] * pitch + mt[2] * thrust
        s3 = mr[3] * roll + mp[3] * pitch + mt[3] * thrust
        y0, y1, y2, y3 = my[0] * yaw, my[1] * yaw, my[2] * yaw, my[3] * yaw
        if (s0 < lo or s1 < lo or s2 < lo or s3 < lo or s0 > 1.0 or s1 > 1.0 or s2 > 1.0 or s3 > 1.0
                or s0 + y0 < lo or s1 + y1 < lo or s2 + y2 < lo or s3 + y3 < lo
                or s0 + y0 > 1.0 or s1 + y1 > 1.0 or s2 + y2 > 1.0 or s3 + y3 > 1.0):
            s0, s1, s2, s3 = self._desaturate4(s0, s1, s2, s3, yaw, lo)
        else:
            s0, s1, s2, s3 = s0 + y0, s1 + y1, s2 + y2, s3 + y3
        # clip + per-motor saturation
        if s0 >= 1.0 - _EPS or s0 <= lo + _EPS or s1 >= 1.0 - _EPS or s1 <= lo + _EPS \
                or s2 >= 1.0 - _EPS or s2 <= lo + _EPS or s3 >= 1.0 - _EPS or s3 <= lo + _EPS:
            sp = [s0, s1, s2, s3]
            self.actuator_sat = self._clip(sp, lo, 1.0)
            s0, s1, s2, s3 = sp
        else:
            self.actuator_sat = _NO_SAT4
        self.f = (s0, s1, s2, s3)
        e0, e1, e2, e3 = self._eff
        ur = roll - (e0[0] * s0 + e0[1] * s1 + e0[2] * s2 + e0[3] * s3)
        up = pitch - (e1[0] * s0 + e1[1] * s1 + e1[2] * s2 + e1[3] * s3)
        uy = yaw - (e2[0] * s0 + e2[1] * s1 + e2[2] * s2 + e2[3] * s3)
        ut = thrust - (e3[0] * s0 + e3[1] * s1 + e3[2] * s2 + e3[3] * s3)
        self.unallocated = (ur, up, uy, ut)
        if ur * ur + up * up + uy * uy < 1e-6:
            self.sat_pos = self.sat_neg = _NO_SAT
        else:
            self.sat_pos = (ur > _EPS, up > _EPS, uy > _EPS)
            self.sat_neg = (ur < -_EPS, up < -_EPS, uy < -_EPS)
        if self._sqrt_model:
            sq = math.sqrt
            self.u = (sq(s0) if s0 > 0.0 else 0.0, sq(s1) if s1 > 0.0 else 0.0,
                      sq(s2) if s2 > 0.0 else 0.0, sq(s3) if s3 > 0.0 else 0.0)
        else:
            fu = self.alloc.f_to_u
            self.u = (fu(s0), fu(s1), fu(s2), fu(s3))
        return self.u

    def _desaturate4(self, s0, s1, s2, s3, yaw, lo):
        """_desaturate for four rotors on locals (same arithmetic, same order)."""
        mr, mp, my, mt = self._mr, self._mp, self._my, self._mt
        g4 = _gain4
        if (s0 < lo or s1 < lo or s2 < lo or s3 < lo or s0 > 1.0 or s1 > 1.0 or s2 > 1.0 or s3 > 1.0):
            for vec, reduce_only in ((mt, True), (mr, False), (mp, False)):
                v0, v1, v2, v3 = vec
                g = g4(v0, v1, v2, v3, s0, s1, s2, s3, lo, 1.0)
                if reduce_only and g > 0.0:
                    continue
                if g != 0.0:
                    s0, s1, s2, s3 = s0 + g * v0, s1 + g * v1, s2 + g * v2, s3 + g * v3
                g = 0.5 * g4(v0, v1, v2, v3, s0, s1, s2, s3, lo, 1.0)
                if g != 0.0:
                    s0, s1, s2, s3 = s0 + g * v0, s1 + g * v1, s2 + g * v2, s3 + g * v3
        s0, s1, s2, s3 = s0 + my[0] * yaw, s1 + my[1] * yaw, s2 + my[2] * yaw, s3 + my[3] * yaw
        if (s0 < lo or s1 < lo or s2 < lo or s3 < lo or s0 > 1.0 or s1 > 1.0 or s2 > 1.0 or s3 > 1.0):
            hi_y = 1.0 + (1.0 - lo) * MINIMUM_YAW_MARGIN
            for vec, hi, reduce_only in ((my, hi_y, False), (mt, 1.0, True)):
                v0, v1, v2, v3 = vec
                g = g4(v0, v1, v2, v3, s0, s1, s2, s3, lo, hi)
                if reduce_only and g > 0.0:
                    continue
                if g != 0.0:
                    s0, s1, s2, s3 = s0 + g * v0, s1 + g * v1, s2 + g * v2, s3 + g * v3
                g = 0.5 * g4(v0, v1, v2, v3, s0, s1, s2, s3, lo, hi)
                if g != 0.0:
                    s0, s1, s2, s3 = s0 + g * v0, s1 + g * v1, s2 + g * v2, s3 + g * v3
        return s0, s1, s2, s3

    def _desaturate(self, sp, yaw, lo, hi):
        """PX4 mixAirmodeDisabled on the roll+pitch+thrust mix ``sp`` (in place), then yaw."""
        n = self._n
        mt, my = self._mt, self._my
        if min(sp) < lo or max(sp) > hi:
            self._desat(sp, mt, lo, hi, True)
            self._desat(sp, self._mr, lo, hi)
            self._desat(sp, self._mp, lo, hi)
        for i in range(n):
            sp[i] += my[i] * yaw
        if min(sp) < lo or max(sp) > hi:
            self._desat(sp, my, lo, hi + (hi - lo) * MINIMUM_YAW_MARGIN)
            self._desat(sp, mt, lo, hi, True)

    @staticmethod
    def _clip(sp, lo, hi):
        sat = [0] * len(sp)
        for i in range(len(sp)):
            s = sp[i]
            if s >= hi - _EPS:
                sat[i] = 1
                if s > hi:
                    sp[i] = hi
            elif s <= lo + _EPS:
                sat[i] = -1
                if s < lo:
                    sp[i] = lo
        return tuple(sat)

    def _mix_n(self, roll, pitch, yaw, thrust):
        """Any rotor count (reference implementation)."""
        n = self._n
        mr, mp, mt = self._mr, self._mp, self._mt
        lo = self._lo
        sp = [mr[i] * roll + mp[i] * pitch + mt[i] * thrust for i in range(n)]
        self._desaturate(sp, yaw, lo, 1.0)
        self.actuator_sat = self._clip(sp, lo, 1.0)
        f = tuple(sp)
        self.f = f
        e0, e1, e2, e3 = self._eff
        ur = roll - sum(e0[i] * f[i] for i in range(n))
        up = pitch - sum(e1[i] * f[i] for i in range(n))
        uy = yaw - sum(e2[i] * f[i] for i in range(n))
        ut = thrust - sum(e3[i] * f[i] for i in range(n))
        self.unallocated = (ur, up, uy, ut)
        if ur * ur + up * up + uy * uy < 1e-6:
            self.sat_pos = self.sat_neg = _NO_SAT
        else:
            self.sat_pos = (ur > _EPS, up > _EPS, uy > _EPS)
            self.sat_neg = (ur < -_EPS, up < -_EPS, uy < -_EPS)
        self.u = tuple(self.alloc.f_to_u(x) for x in f)
        return self.u

    def status(self, time_us: int) -> AllocatorStatus:
        ur, up, uy, ut = self.unallocated
        return AllocatorStatus(time_us, ur * ur + up * up + uy * uy < 1e-6, (ur, up, uy),
                               abs(ut) < 1e-3, ut, self.sat_pos, self.sat_neg, self.actuator_sat)
