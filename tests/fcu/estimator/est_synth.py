"""Synthetic measurements from an analytic trajectory, with a seeded RNG, for the estimator tests.

A trajectory is position NED(t) and Euler angles(t), each component c0 + c1 t + sum A sin(w t + ph),
so velocity, acceleration and body rates are exact. The sensors are what an ideal rigid body
would read (specific force, body rates, the earth field in body axes, pressure altitude, GPS)
plus white noise, constant biases and offsets.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

from fcuemu.fcu.estimator.geo import MapProjection
from fcuemu.fcu.topics import ACCEL_BITS, BARO_BITS, GYRO_BITS, MAG_BITS, GpsSample, SensorSample

G = 9.80665
DT_US = 4000
FIELD_NED = (0.21, 0.015, 0.43)  # gauss, roughly Zurich (about 4 deg declination)


class Signal:
    """c0 + c1 t + sum A sin(w (t - t0) + ph): value and first two derivatives. Before t0 the
    sines hold their t0 value (so a sine starting at ph = -pi/2 starts the motion smoothly)."""

    def __init__(self, c0=0.0, c1=0.0, *sines, t0=0.0):
        self.c0, self.c1, self.sines, self.t0 = c0, c1, sines, t0

    def __call__(self, t):
        v, d1, d2 = self.c0 + self.c1 * t, self.c1, 0.0
        held = t < self.t0
        t = max(0.0, t - self.t0)
        for a, w, ph in self.sines:
            if held:
                v += a * math.sin(ph)
                continue
            s, c = math.sin(w * t + ph), math.cos(w * t + ph)
            v += a * s
            d1 += a * w * c
            d2 -= a * w * w * s
        return v, d1, d2


@dataclass
class Trajectory:
    n: Signal = field(default_factory=Signal)
    e: Signal = field(default_factory=Signal)
    d: Signal = field(default_factory=Signal)
    roll: Signal = field(default_factory=Signal)
    pitch: Signal = field(default_factory=Signal)
    yaw: Signal = field(default_factory=Signal)

    @classmethod
    def static(cls, roll=0.0, pitch=0.0, yaw=0.0):
        return cls(roll=Signal(roll), pitch=Signal(pitch), yaw=Signal(yaw))

    def at(self, t):
        pn, pe, pd = self.n(t), self.e(t), self.d(t)
        (r, rd, _), (p, pdot, _), (y, yd, _) = self.roll(t), self.pitch(t), self.yaw(t)
        return dict(pos=(pn[0], pe[0], pd[0]), vel=(pn[1], pe[1], pd[1]), acc=(pn[2], pe[2], pd[2]),
                    euler=(r, p, y), R=rot(r, p, y),
                    rates=(rd - yd * math.sin(p),
                           pdot * math.cos(r) + yd * math.sin(r) * math.cos(p),
                           -pdot * math.sin(r) + yd * math.cos(r) * math.cos(p)))


def rot(r, p, y):
    """Body FRD -> NED rotation matrix for ZYX Euler angles."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return ((cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy),
            (cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy),
            (-sp, sr * cp, cr * cp))


def to_body(R, v):
    return tuple(R[0][i] * v[0] + R[1][i] * v[1] + R[2][i] * v[2] for i in range(3))


@dataclass
class Sensors:
    """Noise model and rates. Defaults are about the sim's luukkonen airframe."""

    seed: int = 0
    accel_sd: float = 0.05
    gyro_sd: float = 0.005
    mag_sd: float = 0.002
    baro_sd: float = 0.12
    gps_pos_sd: float = 0.2
    gps_alt_sd: float = 0.3
    gps_vel_sd: float = 0.05
    accel_bias: tuple = (0.0, 0.0, 0.0)
    gyro_bias: tuple = (0.0, 0.0, 0.0)
    baro_offset_m: float = 0.0        # pressure altitude - AMSL altitude
    field_ned: tuple = FIELD_NED
    mag_every: int = 1                # IMU samples per mag sample (1 = 250 Hz)
    baro_every: int = 5               # 50 Hz
    gps_every: int = 25               # 10 Hz
    eph_m: float = 0.6
    epv_m: float = 0.9
    fix_type: int = 3
    satellites: int = 12
    lat0: float = 47.397742
    lon0: float = 8.545594
    alt0: float = 488.0


class Synth:
    """Feeds an estimator sample by sample; `hooks` may change the sensors over time."""

    def __init__(self, traj: Trajectory, sensors: Sensors | None = None):
        self.traj = traj
        self.s = sensors or Sensors()
        self.rng = random.Random(self.s.seed)
        self.proj = MapProjection(self.s.lat0, self.s.lon0)
        self.k = 0
        self.gps_enabled = True
        self.mag_enabled = True
        self.baro_enabled = True
        self.extra_bits = 0

    @property
    def t(self):
        return self.k * DT_US * 1e-6

    def sample(self):
        """(SensorSample, GpsSample or None, truth dict) for step k, then advances."""
        s, g = self.s, self.rng.gauss
        k, t = self.k, self.k * DT_US * 1e-6
        tr = self.traj.at(t)
        R = tr["R"]
        acc = tr["acc"]
        f = to_body(R, (acc[0], acc[1], acc[2] - G))
        accel = tuple(f[i] + s.accel_bias[i] + g(0.0, s.accel_sd) for i in range(3))
        gyro = tuple(tr["rates"][i] + s.gyro_bias[i] + g(0.0, s.gyro_sd) for i in range(3))
        bits = ACCEL_BITS | GYRO_BITS | self.extra_bits
        m = to_body(R, s.field_ned)
        mag = tuple(m[i] + g(0.0, s.mag_sd) for i in range(3))
        if self.mag_enabled and k % s.mag_every == 0:
            bits |= MAG_BITS
        alt = s.alt0 - tr["pos"][2]
        baro_alt = alt + s.baro_offset_m + g(0.0, s.baro_sd)
        if self.baro_enabled and k % s.baro_every == 0:
            bits |= BARO_BITS
        sample = SensorSample(k * DT_US, accel, gyro, mag, 1013.25, baro_alt, 20.0, bits)
        gps = None
        if self.gps_enabled and k % s.gps_every == 0:
            n, e = tr["pos"][0] + g(0.0, s.gps_pos_sd), tr["pos"][1] + g(0.0, s.gps_pos_sd)
            lat, lon = self.proj.reproject(n, e)
            vel = tuple(v + g(0.0, s.gps_vel_sd) for v in tr["vel"])
            gps = GpsSample(k * DT_US, s.fix_type, lat, lon, alt + g(0.0, s.gps_alt_sd), s.eph_m, s.epv_m,
                            vel, s.satellites)
        self.k += 1
        return sample, gps, tr

    def run(self, est, seconds, every=None):
        """Step `est` for `seconds`; returns [(truth, estimate)] (every `every` samples, default all)."""
        out = []
        for i in range(int(round(seconds * 1e6 / DT_US))):
            sample, gps, tr = self.sample()
            if gps is not None:
                est.update_gps(gps)
            e = est.update_imu(sample)
            if every is None or i % every == 0:
                out.append((tr, e))
        return out


def angle_err_deg(a, b):
    """Smallest difference of two angles (rad), in degrees."""
    d = (a - b + math.pi) % (2 * math.pi) - math.pi
    return abs(math.degrees(d))


def tilt_err_deg(e, tr):
    """Angle between the estimated and true down directions in body axes, degrees (yaw-free)."""
    qw, qx, qy, qz = e.q_wxyz
    # third row of R(q): NED down in body axes
    z_est = (2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy))
    R = tr["R"]
    z_true = R[2]
    c = sum(a * b for a, b in zip(z_est, z_true))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))
