"""Position and velocity: decoupled per-axis Kalman filters aided by GPS and baro.

North and east: states [p, v, accel bias] each, one shared covariance (same noise, same
measurements); vertical: [z, vz, accel bias, baro offset]. All are predicted at IMU rate with the
accelerometer rotated to NED plus gravity (`propagate`), corrected by GPS position (noise
max(eph|epv, EKF2_GPS_P_NOISE)) and velocity, and baro altitude (averaged to BARO_FUSE_S).

Frames: the local NED origin is the GPS fix that completes EKF2_REQ_GPS_H seconds of passing
checks (PX4's rule); horizontal position restarts at 0 there. Heights use a datum h0 with
altitude AMSL = h0 - z: before GPS h0 is the first baro reading, at the origin it becomes
gps_alt + z (z stays continuous; h0 is the reference altitude reported). Baro reads
h0 - z + offset; the offset is learnt once GPS gives the AMSL altitude.

Each measurement is gated; a measurement rejected (or absent) for longer than GPS_TIMEOUT_S /
BARO_TIMEOUT_S is taken as the truth on its next good sample (state reset), as PX4 resets to GPS
after a loss. Position stays valid EKF2_NOAID_TOUT after the last horizontal GPS fusion.
"""

from __future__ import annotations

from collections import deque
from math import isfinite, sqrt

from .config import GPS_CHECK_EPH, GPS_CHECK_EPV, GPS_CHECK_NSATS
from .geo import MapProjection
from .kalman import AxisFilter

GPS_TIMEOUT_S = 0.5       # no good GPS for this long: GPS lost (dead reckoning starts)
BARO_TIMEOUT_S = 0.5
BARO_FUSE_S = 0.04        # baro samples are averaged and fused at 25 Hz
COV_REFRESH_S = 0.1       # covariance (eph/epv) refreshed at least this often between fusions
ACC_BIAS_SD = 0.2         # m/s^2, initial accel bias uncertainty
BARO_DRIFT = 0.01         # m/sqrt(s), random walk of the baro offset
LIN_ACC_WINDOW_S = 0.45   # GPS velocity window for the linear acceleration (ATT_ACC_COMP)
PSD_PERIOD_S = 0.01       # EKF2_ACC_NOISE is white noise at PX4's 10 ms filter period
TILT_PSD = 0.01           # (m/s^2)^2/Hz more horizontally: the attitude filter's tilt error
                          # (~0.01 rad x g, correlated over ~1 s) that an EKF would estimate
H_POS = ((0, 1.0),)
H_VEL = ((1, 1.0),)
H_BARO = ((0, -1.0), (3, 1.0))


def gps_check(gps, cfg) -> str:
    """Why this GPS sample may not be used ("" when it may), in EKF2_GPS_CHECK's terms."""
    if gps.fix_type < 3:
        return f"no 3D GPS fix (fix type {gps.fix_type})"
    if not (isfinite(gps.lat_deg) and isfinite(gps.lon_deg) and isfinite(gps.alt_amsl_m)
            and isfinite(gps.eph_m) and isfinite(gps.epv_m) and all(isfinite(v) for v in gps.vel_ned_m_s)):
        return "GPS data not finite"
    if cfg.gps_check & GPS_CHECK_NSATS and gps.satellites < cfg.req_nsats:
        return f"GPS satellites {gps.satellites} < {cfg.req_nsats}"
    if cfg.gps_check & GPS_CHECK_EPH and not gps.eph_m <= cfg.req_eph_m:
        return f"GPS horizontal accuracy {gps.eph_m:.1f} m > {cfg.req_eph_m:.1f} m"
    if cfg.gps_check & GPS_CHECK_EPV and not gps.epv_m <= cfg.req_epv_m:
        return f"GPS vertical accuracy {gps.epv_m:.1f} m > {cfg.req_epv_m:.1f} m"
    return ""


class PositionFilter:
    def __init__(self, cfg):
        self.hor = AxisFilter(3, 0.0, 0.0)
        self.ver = AxisFilter(4, 0.0, 0.0, BARO_DRIFT ** 2)
        self.origin: MapProjection | None = None
        self.configure(cfg)
        self.reset()

    def configure(self, cfg) -> None:
        """New tuning, state kept (noises apply from the next prediction/fusion)."""
        self.cfg = cfg
        q_acc = cfg.acc_noise ** 2 * PSD_PERIOD_S
        q_bias = cfg.acc_bias_noise ** 2
        self.hor.q_acc, self.hor.q_bias = q_acc + TILT_PSD, q_bias
        self.ver.q_acc, self.ver.q_bias = q_acc, q_bias
        self._r_baro = cfg.baro_noise_m ** 2
        self._noaid_us = int(round(cfg.noaid_timeout_s * 1e6))
        if self.origin is not None:
            self._update_validity()

    def reset(self) -> None:
        self.xn = [0.0, 0.0, 0.0]
        self.xe = [0.0, 0.0, 0.0]
        self.xd = [0.0, 0.0, 0.0, 0.0]
        self.hor.init((0.0, 0.0, 0.0))
        self.ver.init((self._r_baro, 0.01, ACC_BIAS_SD ** 2, 0.0))
        self.acc_n = self.acc_e = self.acc_d = 0.0   # bias-corrected NED acceleration
        self.origin: MapProjection | None = None
        self.h0: float | None = None                  # height datum, AMSL = h0 - z
        self.baro_init = False
        self.eph = self.epv = 99.0
        self.valid_until_us = -1                      # horizontal position valid while t <= this
        self._t_cov_us = None                         # time the covariances are predicted to
        self.t_next_refresh_us = 0
        # measurement bookkeeping (IMU-clock microseconds; None = never)
        self.t_pos_us = self.t_vel_us = self.t_alt_us = self.t_vd_us = None  # last accepted
        self.t_baro_us = None                          # last baro sample
        self.t_baro_fused_us = None
        self._baro_sum, self._baro_n = 0.0, 0
        self._t_baro_window_us = None
        self.gps_reason = ""                           # why the last GPS sample was refused
        self.t_gps_us = None                           # last GPS sample (any)
        self.t_gps_good_us = None                      # last GPS sample passing the checks
        self.gps_good_since_us = None
        self.lin_acc = (0.0, 0.0, 0.0)                 # GPS-derived NED acceleration
        self._gps_vel_hist = deque()                   # (t_s, vel) of recent good GPS samples

    # -- IMU rate ---------------------------------------------------------------------------------
    def propagate(self, dt: float, an: float, ae: float, ad: float) -> None:
        """Mean prediction over dt with the NED acceleration (accelerometer rotated + gravity)."""
        h = 0.5 * dt * dt
        x = self.xd
        ad -= x[2]
        x[0] += x[1] * dt + ad * h
        x[1] += ad * dt
        self.acc_d = ad
        if self.origin is not None:
            x = self.xn
            an -= x[2]
            x[0] += x[1] * dt + an * h
            x[1] += an * dt
            x = self.xe
            ae -= x[2]
            x[0] += x[1] * dt + ae * h
            x[1] += ae * dt
            self.acc_n, self.acc_e = an, ae

    def add_baro(self, t_us: int, alt_m: float) -> None:
        """A new baro sample; fused as the mean of the samples every BARO_FUSE_S."""
        if not isfinite(alt_m):
            return
        self.t_baro_us = t_us
        self._baro_sum += alt_m
        self._baro_n += 1
        if self._t_baro_window_us is None or t_us - self._t_baro_window_us >= BARO_FUSE_S * 1e6:
            self._t_baro_window_us = t_us
            h = self._baro_sum / self._baro_n
            self._baro_sum, self._baro_n = 0.0, 0
            self._fuse_baro(t_us, h)

    # -- baro ---------------------------------------------------------------------------------------
    def _fuse_baro(self, t_us: int, h: float) -> None:
        x = self.xd
        if self.h0 is None:  # first height ever: the datum
            self.h0 = h + x[0]
            self.baro_init = True
            self.t_baro_fused_us = t_us
            return
        if not self.baro_init:  # datum from GPS already: learn the offset
            self._reset_baro_offset(t_us, h, self._r_baro + self.ver.P[0][0])
            return
        self.predict_cov(t_us)
        innov = h - (self.h0 - x[0] + x[3])
        if self.ver.fuse(H_BARO, (x,), (innov,), self._r_baro, self.cfg.baro_gate):
            self.t_baro_fused_us = t_us
        elif stale(t_us, self.t_baro_fused_us, BARO_TIMEOUT_S):
            self._reset_baro_offset(t_us, h, self._r_baro)
        self._update_accuracy()

    def _reset_baro_offset(self, t_us, h, variance) -> None:
        self.xd[3] = h - (self.h0 - self.xd[0])
        self.ver.reset_state(3, variance)
        self.baro_init = True
        self.t_baro_fused_us = t_us

    # -- GPS ----------------------------------------------------------------------------------------
    def on_gps(self, t_us: int, gps) -> None:
        cfg = self.cfg
        self.t_gps_us = t_us
        self.gps_reason = gps_check(gps, cfg)
        if self.gps_reason:
            self.gps_good_since_us = None
            self._gps_vel_hist.clear()
            return
        if self.gps_good_since_us is None:
            self.gps_good_since_us = t_us
        self._update_lin_acc(t_us, gps.vel_ned_m_s)
        self.t_gps_good_us = t_us
        r_pos = max(gps.eph_m, cfg.gps_pos_noise_m) ** 2
        r_alt = max(gps.epv_m, cfg.gps_pos_noise_m) ** 2
        r_vel = cfg.gps_vel_noise_m_s ** 2
        vn, ve, vd = gps.vel_ned_m_s
        if self.origin is None:
            if (t_us - self.gps_good_since_us) * 1e-6 >= cfg.req_gps_good_s:
                self._set_origin(t_us, gps, r_pos, r_alt, r_vel)
            return
        self.predict_cov(t_us)
        north, east = self.origin.project(gps.lat_deg, gps.lon_deg)
        xn, xe, xd = self.xn, self.xe, self.xd
        hor, ver = self.hor, self.ver
        if hor.fuse(H_POS, (xn, xe), (north - xn[0], east - xe[0]), r_pos, cfg.gps_pos_gate):
            self.t_pos_us = t_us
        elif stale(t_us, self.t_pos_us, GPS_TIMEOUT_S):
            xn[0], xe[0] = north, east
            hor.reset_state(0, r_pos)
            self.t_pos_us = t_us
        if hor.fuse(H_VEL, (xn, xe), (vn - xn[1], ve - xe[1]), r_vel, cfg.gps_vel_gate):
            self.t_vel_us = t_us
        elif stale(t_us, self.t_vel_us, GPS_TIMEOUT_S):
            xn[1], xe[1] = vn, ve
            hor.reset_state(1, r_vel)
            self.t_vel_us = t_us
        z = self.h0 - gps.alt_amsl_m
        if ver.fuse(H_POS, (xd,), (z - xd[0],), r_alt, cfg.gps_pos_gate):
            self.t_alt_us = t_us
        elif stale(t_us, self.t_alt_us, GPS_TIMEOUT_S):
            xd[3] += z - xd[0]  # baro keeps reading the same: its offset moves with z
            xd[0] = z
            ver.reset_state(0, r_alt)
            self.t_alt_us = t_us
        if ver.fuse(H_VEL, (xd,), (vd - xd[1],), r_vel, cfg.gps_vel_gate):
            self.t_vd_us = t_us
        elif stale(t_us, self.t_vd_us, GPS_TIMEOUT_S):
            xd[1] = vd
            ver.reset_state(1, r_vel)
            self.t_vd_us = t_us
        self._update_accuracy()
        self._update_validity()

    def _set_origin(self, t_us, gps, r_pos, r_alt, r_vel) -> None:
        self.origin = MapProjection(gps.lat_deg, gps.lon_deg)
        vn, ve, vd = gps.vel_ned_m_s
        self.xn[:] = [0.0, vn, 0.0]
        self.xe[:] = [0.0, ve, 0.0]
        self.hor.init((r_pos, r_vel, ACC_BIAS_SD ** 2))
        h0 = gps.alt_amsl_m + self.xd[0]
        if self.h0 is not None and self.baro_init:  # keep the baro prediction, now uncertain
            self.xd[3] += self.h0 - h0
            self.ver.P[3][3] += r_alt
        self.h0 = h0
        self.predict_cov(t_us)
        self.t_pos_us = self.t_vel_us = self.t_alt_us = self.t_vd_us = t_us
        self._update_accuracy()
        self._update_validity()

    def _update_lin_acc(self, t_us, vel) -> None:
        """Least-squares slope of the GPS velocities of the last LIN_ACC_WINDOW_S (>= 3 samples):
        a two-sample difference would carry ~1 m/s^2 of noise into the tilt correction."""
        if not self.cfg.acc_comp:
            return
        hist = self._gps_vel_hist
        hist.append((t_us * 1e-6, vel))
        while hist[-1][0] - hist[0][0] > LIN_ACC_WINDOW_S:
            hist.popleft()
        if len(hist) < 3:
            self.lin_acc = (0.0, 0.0, 0.0)
            return
        tm = sum(t for t, _ in hist) / len(hist)
        stt = sum((t - tm) ** 2 for t, _ in hist)
        self.lin_acc = tuple(sum((t - tm) * v[i] for t, v in hist) / stt for i in range(3))

    # -- covariance, accuracy, validity ---------------------------------------------------------
    def predict_cov(self, t_us: int) -> None:
        """Covariances to t_us (before a fusion, or every COV_REFRESH_S: eph/epv grow meanwhile)."""
        if self._t_cov_us is not None:
            dt = (t_us - self._t_cov_us) * 1e-6
            if self.origin is not None:
                self.hor.predict(dt)
            self.ver.predict(dt)
        self._t_cov_us = t_us
        self.t_next_refresh_us = t_us + int(COV_REFRESH_S * 1e6)
        self._update_accuracy()

    def _update_accuracy(self) -> None:
        """eph/epv as PX4 reports them: sqrt(var_n + var_e) and sqrt(var_d)."""
        if self.origin is not None:
            self.eph = sqrt(2.0 * self.hor.P[0][0])
        self.epv = sqrt(self.ver.P[0][0])

    def _update_validity(self) -> None:
        aided = max(self.t_pos_us, self.t_vel_us)
        self.valid_until_us = aided + self._noaid_us

    def dead_reckoning(self, t_us: int) -> bool:
        return self.origin is not None and stale(t_us, max(self.t_pos_us, self.t_vel_us), GPS_TIMEOUT_S)


def stale(t_us: int, t_last_us, timeout_s: float) -> bool:
    """Nothing since t_last_us (None: never) for longer than timeout_s."""
    return t_last_us is None or t_us - t_last_us > timeout_s * 1e6
