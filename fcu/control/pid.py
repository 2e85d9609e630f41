"""A reusable, deterministic PID: derivative on measurement, first-order D low-pass, anti-windup.

Output (PX4's order: the output uses the integral of the previous steps, then the
integral is advanced)::

    out = kp*e + I - kd*D + ff*sp,      e = sp - meas
    D   = lowpass(d meas / dt)           (or the caller's own measured rate, unfiltered)
    I  += f(e) * ki * e' * dt            clamped to [-int_lim, +int_lim]

where ``e'`` is the error with its component in a saturated direction removed:
``sat_pos`` (the actuator cannot give more, e.g. the allocator's flag) stops
integration of positive errors, ``sat_neg`` of negative ones; the PID's own
``out_lim`` clipping sets the same flags. ``f(e) = max(0, 1 - (e/i_err_scale)^2)``
is PX4's rate-loop "I term factor" (off when ``i_err_scale`` is 0).

All state is in plain attributes (``integral``, ``d_filt``, ``prev_meas``,
``have_prev``); ``snapshot()``/``restore()`` give it as a tuple. No clock, no I/O:
the caller passes ``dt``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

_INF = math.inf


def lowpass_alpha(cutoff_hz: float, dt: float) -> float:
    """Coefficient of y += alpha*(x - y) for a first-order low-pass; 1.0 means no filtering."""
    if cutoff_hz <= 0.0 or dt <= 0.0:
        return 1.0
    rc = 1.0 / (2.0 * math.pi * cutoff_hz)
    return dt / (dt + rc)


@dataclass(frozen=True, slots=True)
class PidGains:
    kp: float
    ki: float = 0.0
    kd: float = 0.0
    ff: float = 0.0
    int_lim: float = _INF       # |I| limit, in output units
    out_lim: float = _INF       # |out| limit, in output units
    d_cutoff_hz: float = 0.0    # first-order low-pass on the measured derivative; 0 = off
    i_err_scale: float = 0.0    # PX4's I-factor: error at which the I gain fades to 0; 0 = off


class Pid:
    """One PID axis. Gains can be swapped (``set_gains``) without losing state."""

    __slots__ = ("kp", "ki", "kd", "ff", "int_lim", "out_lim", "d_cutoff_hz", "i_err_scale",
                 "integral", "d_filt", "prev_meas", "have_prev", "_alpha", "_alpha_dt")

    def __init__(self, gains: PidGains):
        self.integral = 0.0
        self.d_filt = 0.0
        self.prev_meas = 0.0
        self.have_prev = False
        self.set_gains(gains)

    def set_gains(self, g: PidGains) -> None:
        self.kp, self.ki, self.kd, self.ff = g.kp, g.ki, g.kd, g.ff
        self.int_lim, self.out_lim = g.int_lim, g.out_lim
        self.d_cutoff_hz, self.i_err_scale = g.d_cutoff_hz, g.i_err_scale
        self._alpha_dt = -1.0  # recompute the filter coefficient on the next step
        self._alpha = 1.0
        if self.integral > self.int_lim:
            self.integral = self.int_lim
        elif self.integral < -self.int_lim:
            self.integral = -self.int_lim

    def reset(self, integral: float = 0.0) -> None:
        """Forget the derivative history and set the integral (default 0)."""
        self.integral = max(-self.int_lim, min(self.int_lim, integral))
        self.d_filt = 0.0
        self.have_prev = False

    def snapshot(self) -> tuple[float, float, float, bool]:
        return (self.integral, self.d_filt, self.prev_meas, self.have_prev)

    def restore(self, state: tuple[float, float, float, bool]) -> None:
        self.integral, self.d_filt, self.prev_meas, self.have_prev = state

    def update(self, sp: float, meas: float, dt: float, sat_pos: bool = False,
               sat_neg: bool = False, meas_rate: float | None = None, sp_rate: float = 0.0,
               integrate: bool = True) -> float:
        """One step. ``meas_rate``: the measurement's derivative if the caller knows it (then it
        is used as is, unfiltered); ``sp_rate``: the setpoint's derivative (D acts on
        ``sp_rate - rate``). ``integrate=False`` holds the integral (e.g. landed)."""
        e = sp - meas
        if meas_rate is None:
            if self.have_prev and dt > 0.0:
                if dt != self._alpha_dt:
                    self._alpha = lowpass_alpha(self.d_cutoff_hz, dt)
                    self._alpha_dt = dt
                self.d_filt += self._alpha * ((meas - self.prev_meas) / dt - self.d_filt)
            self.prev_meas = meas
            self.have_prev = True
            rate = self.d_filt
        else:
            rate = meas_rate
        out = self.kp * e + self.integral + self.kd * (sp_rate - rate) + self.ff * sp
        lim = self.out_lim
        if out > lim:
            out = lim
            sat_pos = True
        elif out < -lim:
            out = -lim
            sat_neg = True
        if integrate and self.ki != 0.0 and dt > 0.0:
            if sat_pos and e > 0.0:
                e = 0.0
            elif sat_neg and e < 0.0:
                e = 0.0
            k = self.ki
            if self.i_err_scale > 0.0:
                f = e / self.i_err_scale
                f = 1.0 - f * f
                k = k * f if f > 0.0 else 0.0
            i = self.integral + k * e * dt
            if i == i:  # not NaN: a bad sample never poisons the integral
                il = self.int_lim
                self.integral = il if i > il else (-il if i < -il else i)
        return out
