"""GPS receiver: position (WGS84 via sim.geodesy) and NED velocity with noise and a per-run offset.

Fast start by default: a 3D fix from t = 0. With fix_delay_s > 0 the receiver first reports
fix_type 1 (no fix) with satellites climbing and eph/epv 99.99 m, then a 3D fix.
"""

from __future__ import annotations

import math

from ..airframe import GpsNoise
from ..geodesy import LocalFrame
from ..rng import NormalStream
from .common import Schedule
from .readings import GpsReading

FIX_NONE, FIX_3D = 1, 3


class Gps:
    def __init__(self, cfg: GpsNoise, frame: LocalFrame, seed: int, noise: bool, fix_delay_s: float = 0.0):
        self.cfg = cfg
        self.frame = frame
        self.noise = noise
        self.fix_delay_us = int(round(max(0.0, fix_delay_s) * 1e6))
        self.stream = NormalStream(seed, "gps")
        self.schedule = Schedule(cfg.rate_hz)
        if noise:
            bn, be, bd = self.stream.take(3)
            self.bias = (cfg.bias_std_h_m * bn, cfg.bias_std_h_m * be, cfg.bias_std_v_m * bd)
        else:
            self.bias = (0.0, 0.0, 0.0)

    def sample(self, t_us: int, pos_ned_m, vel_ned_m_s) -> GpsReading:
        c = self.cfg
        n, e, d = pos_ned_m
        vn, ve, vd = vel_ned_m_s
        if self.noise:
            z = self.stream.take(6)
            b = self.bias
            n += b[0] + c.noise_std_h_m * z[0]
            e += b[1] + c.noise_std_h_m * z[1]
            d += b[2] + c.noise_std_v_m * z[2]
            vn += c.noise_std_vel_m_s * z[3]
            ve += c.noise_std_vel_m_s * z[4]
            vd += c.noise_std_vel_m_s * z[5]
        lat, lon, alt = self.frame.ned_to_geodetic(n, e, d)
        cog = math.degrees(math.atan2(ve, vn)) % 360.0
        if t_us < self.fix_delay_us:
            sats = int(c.satellites * t_us / self.fix_delay_us)
            return GpsReading(t_us, FIX_NONE, lat, lon, alt, 99.99, 99.99, (vn, ve, vd), cog, sats)
        return GpsReading(t_us, FIX_3D, lat, lon, alt, c.eph_m, c.epv_m, (vn, ve, vd), cog, c.satellites)
