"""The estimator core: SensorSample / GpsSample in, Estimate out, plus a health report.

Pure: no I/O, no clock (time is the samples' time_us, the lockstep HIL clock), no randomness;
the same inputs give bit-identical outputs. Tuning is an EstimatorConfig.

    est = Estimator(EstimatorConfig.from_params(params))
    est.update_gps(gps)          # whenever a GpsSample arrives (before the IMU sample of its time)
    e = est.update_imu(sample)   # every SensorSample (mag/baro used when fields_updated says new)
    est.estimate, est.status     # latest Estimate; EstimatorStatus (built when read)
"""

from __future__ import annotations

from dataclasses import dataclass
from math import asin, atan2

from fcuemu.fcu.topics import (ACCEL_BITS, BARO_BITS, GYRO_BITS, MAG_BITS, RESET_BIT, Estimate, GpsSample,
                               SensorSample, Vec3)

from .attitude import G, AttitudeFilter
from .config import EstimatorConfig
from .position import BARO_TIMEOUT_S, GPS_TIMEOUT_S, PositionFilter, stale
from .validator import Validator

MAX_DT_S = 0.05        # longest IMU interval integrated (a longer gap is clamped)
MAX_DT_US = int(MAX_DT_S * 1e6)
MAG_TIMEOUT_S = 0.5
MAG_DT_MAX_S = 0.1
PREFIX = "estimator: "
IMU_TIMEOUT_S = 0.05
IMU_BITS = ACCEL_BITS | GYRO_BITS
# Sensor validation (validator.py): stuck after this many identical samples in the air (0.4 s of IMU,
# 0.5 s of magnetometer, 1 s of barometer); garbage: a jump no flight makes in one sample period.
IMU_STUCK_N, MAG_STUCK_N, BARO_STUCK_N = 100, 50, 50
GYRO_JUMP_RAD_S, ACCEL_JUMP_M_S2, MAG_JUMP_GAUSS, BARO_JUMP_M = 5.0, 30.0, 0.5, 20.0


@dataclass(frozen=True, slots=True)
class EstimatorStatus:
    """The estimator's health, for arming checks and failsafes. `reason` is the first problem."""

    time_us: int
    attitude_ok: bool          # roll/pitch aligned
    heading_ok: bool           # yaw aligned to a fresh magnetometer
    local_position_ok: bool    # local NED position/velocity usable (GPS-aided or briefly dead reckoned)
    global_position_ok: bool   # and the local origin is known in lat/lon/alt
    converged: bool            # everything above and every sensor fresh: ready to arm
    reason: str = ""
    reasons: tuple[str, ...] = ()
    gps_ok: bool = False
    mag_ok: bool = False
    baro_ok: bool = False
    dead_reckoning: bool = False
    gyro_ok: bool = False
    accel_ok: bool = False
    sensor_faults: tuple[str, ...] = ()  # e.g. ("gyro stuck", "magnetometer no data"), for the commander
    gyro_bias_frd_rad_s: Vec3 = (0.0, 0.0, 0.0)
    eph_m: float = 99.0
    epv_m: float = 99.0


class Estimator:
    def __init__(self, config: EstimatorConfig | None = None):
        self.config = config if config is not None else EstimatorConfig.default()
        self._att = AttitudeFilter(self.config)
        self._pos = PositionFilter(self.config)
        self.resets = 0
        self.bad_imu_samples = 0
        self.in_air = False  # set by the firmware from the vehicle status (the stuck checks run in the air)
        self._v_gyro = Validator("gyro", IMU_TIMEOUT_S, IMU_STUCK_N, GYRO_JUMP_RAD_S)
        self._v_accel = Validator("accel", IMU_TIMEOUT_S, IMU_STUCK_N, ACCEL_JUMP_M_S2)
        self._v_mag = Validator("magnetometer", MAG_TIMEOUT_S, MAG_STUCK_N, MAG_JUMP_GAUSS, (0.05, 1.5))
        self._v_baro = Validator("barometer", BARO_TIMEOUT_S, BARO_STUCK_N, BARO_JUMP_M)
        self._t_clock_us: int | None = None
        self._realign = False
        self._reset()

    def set_config(self, config: EstimatorConfig) -> None:
        """Retune in flight (a parameter changed): the state is kept, nothing re-initialises."""
        self.config = config
        self._att.configure(config)
        self._pos.configure(config)

    def realign_attitude(self) -> None:
        """Start the attitude over from the next sample, as at boot (the vehicle at rest after a sensor
        calibration: the calibration changed what the sensors read)."""
        self._realign = True

    def _reset(self) -> None:
        self._att.reset()
        self._pos.reset()
        self._t_us: int | None = None
        self._t_mag_us: int | None = None
        self.estimate = Estimate()

    # -- inputs -------------------------------------------------------------------------------------
    def update_gps(self, gps: GpsSample) -> None:
        # its own time stamp (the lockstep clock; the sim stamps it with the IMU sample that
        # follows), kept within [last IMU sample, + MAX_DT_S] against a foreign clock
        t = gps.time_us
        if self._t_us is not None:
            t = min(max(t, self._t_us), self._t_us + MAX_DT_US)
        pos = self._pos
        pos.on_gps(t, gps)
        if self.config.acc_comp and pos.t_gps_good_us == t and not self._att.aligning:
            self._att.set_linear_accel(*pos.lin_acc)  # (alignment assumes a vehicle at rest)

    def update_imu(self, s: SensorSample) -> Estimate:
        t = s.time_us
        fu = s.fields_updated
        t_prev = self._t_us
        if fu & RESET_BIT or (t_prev is not None and t < t_prev):
            self.resets += 1
            self._reset()
            t_prev = None
        att = self._att
        pos = self._pos
        self._t_clock_us = t
        in_air = self.in_air
        # validation (validator.py): each sensor by its own new samples; a failed one is not used
        good = fu & IMU_BITS == IMU_BITS
        if fu & GYRO_BITS:
            good &= self._v_gyro.put(t, s.gyro_frd_rad_s, in_air)
        if fu & ACCEL_BITS:
            good &= self._v_accel.put(t, s.accel_frd_m_s2, in_air)
        if fu & MAG_BITS and not self._v_mag.put(t, s.mag_frd_gauss, in_air):
            fu &= ~MAG_BITS
        if fu & BARO_BITS and not self._v_baro.put(t, (s.baro_alt_m,), in_air):
            fu &= ~BARO_BITS
        if not good:  # no new IMU data, or a failed IMU: nothing to integrate
            return self.estimate
        ax, ay, az = s.accel_frd_m_s2
        gx, gy, gz = s.gyro_frd_rad_s
        finite = ax + ay + az + gx + gy + gz
        if finite - finite != 0.0:  # NaN or inf: a corrupt sample is skipped, not integrated
            self.bad_imu_samples += 1
            return self.estimate
        self._t_us = t
        if self._realign and t_prev is not None:
            self._realign = False
            att.reset()
            att.init(s.accel_frd_m_s2, s.mag_frd_gauss)
        if t_prev is None:  # first sample: fast start
            mag = s.mag_frd_gauss if fu & MAG_BITS else None
            att.init(s.accel_frd_m_s2, mag, s.gyro_frd_rad_s)
            if mag is not None:
                self._t_mag_us = t
            if fu & BARO_BITS:
                pos.add_baro(t, s.baro_alt_m)
        elif t > t_prev:
            dt = (t - t_prev) * 1e-6
            if dt > MAX_DT_S:
                dt = MAX_DT_S
            if fu & MAG_BITS:
                mag = s.mag_frd_gauss
                tm = self._t_mag_us
                mag_dt = dt if tm is None else min((t - tm) * 1e-6, MAG_DT_MAX_S)
                self._t_mag_us = t
            else:
                mag = None
                mag_dt = 0.0
            att.update(dt, ax, ay, az, gx, gy, gz, mag, mag_dt)
            pos.propagate(dt,
                          att.r00 * ax + att.r01 * ay + att.r02 * az,
                          att.r10 * ax + att.r11 * ay + att.r12 * az,
                          att.r20 * ax + att.r21 * ay + att.r22 * az + G)
            if fu & BARO_BITS:
                pos.add_baro(t, s.baro_alt_m)
            if t >= pos.t_next_refresh_us:
                self._refresh(t)
        xn, xe, xd = pos.xn, pos.xe, pos.xd
        r20 = att.r20
        local = t <= pos.valid_until_us  # local needs the origin
        origin = pos.origin
        e = self.estimate = Estimate(
            time_us=t, q_wxyz=(att.qw, att.qx, att.qy, att.qz), rates_frd_rad_s=(att.wx, att.wy, att.wz),
            roll_rad=atan2(att.r21, att.r22), pitch_rad=asin(-1.0 if r20 > 1.0 else (1.0 if r20 < -1.0 else -r20)),
            yaw_rad=atan2(att.r10, att.r00),
            pos_ned_m=(xn[0], xe[0], xd[0]), vel_ned_m_s=(xn[1], xe[1], xd[1]),
            accel_ned_m_s2=(pos.acc_n, pos.acc_e, pos.acc_d),
            ref_lat_deg=origin.lat0_deg if origin is not None else 0.0,
            ref_lon_deg=origin.lon0_deg if origin is not None else 0.0,
            ref_alt_amsl_m=pos.h0 if origin is not None else 0.0,
            attitude_valid=not att.aligning, local_valid=local, global_valid=local,
            dist_bottom_m=-xd[0], eph_m=pos.eph, epv_m=pos.epv)
        return e

    def _refresh(self, t: int) -> None:
        """A few times a second: covariance growth between fusions, GPS-loss side effects."""
        pos = self._pos
        pos.predict_cov(t)
        if self._att.comp and stale(t, pos.t_gps_good_us, GPS_TIMEOUT_S):
            self._att.set_linear_accel(0.0, 0.0, 0.0)
            pos.lin_acc = (0.0, 0.0, 0.0)

    # -- health -------------------------------------------------------------------------------------
    @property
    def status(self) -> EstimatorStatus:
        t = self._t_us
        att, pos, cfg = self._att, self._pos, self.config
        if t is None:
            return EstimatorStatus(0, False, False, False, False, False, PREFIX + "no IMU data",
                                   (PREFIX + "no IMU data",))
        t = max(t, self._t_clock_us)
        faults = tuple(f"{v.name} {st}" for v in (self._v_gyro, self._v_accel, self._v_mag, self._v_baro)
                       if (st := v.state(t)))
        gyro_ok, accel_ok = not self._v_gyro.state(t), not self._v_accel.state(t)
        reasons = [f for f in faults if f.startswith(("gyro", "accel"))]
        attitude_ok = not att.aligning and gyro_ok and accel_ok
        if att.aligning:
            reasons.append(f"aligning attitude ({att.align_left_s:.1f} s left)")
        mag_ok = self._t_mag_us is not None and not stale(t, self._t_mag_us, MAG_TIMEOUT_S) and not self._v_mag.fault
        if self._t_mag_us is None:
            reasons.append("no magnetometer data")
        elif self._v_mag.fault:
            reasons.append(f"magnetometer {self._v_mag.fault}")
        elif not mag_ok:
            reasons.append(f"magnetometer stale (no data for {(t - self._t_mag_us) * 1e-6:.1f} s)")
        heading_ok = attitude_ok and att.yaw_initialised and mag_ok
        baro_ok = pos.t_baro_us is not None and not stale(t, pos.t_baro_us, BARO_TIMEOUT_S) and not self._v_baro.fault
        if pos.t_baro_us is None:
            reasons.append("no barometer data")
        elif self._v_baro.fault:
            reasons.append(f"barometer {self._v_baro.fault}")
        elif not baro_ok:
            reasons.append(f"barometer stale (no data for {(t - pos.t_baro_us) * 1e-6:.1f} s)")
        local_ok = t <= pos.valid_until_us
        global_ok = local_ok and pos.origin is not None
        gps_ok = not stale(t, pos.t_gps_good_us, GPS_TIMEOUT_S)
        dead = pos.dead_reckoning(t)
        why = pos.gps_reason
        if pos.origin is None:
            if why and pos.t_gps_us is not None and not stale(t, pos.t_gps_us, GPS_TIMEOUT_S):
                reasons.append(why)
            elif not gps_ok:
                reasons.append("no GPS data" if pos.t_gps_us is None else
                               f"no GPS data for {(t - pos.t_gps_us) * 1e-6:.1f} s")
            else:
                good = (t - pos.gps_good_since_us) * 1e-6
                reasons.append(f"GPS checks passing for {good:.1f} s of {cfg.req_gps_good_s:.1f} s"
                               " required (EKF2_REQ_GPS_H)")
        elif not gps_ok or dead:
            last = pos.t_gps_good_us
            lost = f"GPS lost for {(t - last) * 1e-6:.1f} s" if last is not None else "GPS lost"
            if why:
                lost += f" ({why})"
            reasons.append(lost + (", dead reckoning" if local_ok else ", position invalid"))
        converged = (attitude_ok and heading_ok and local_ok and global_ok and gps_ok and mag_ok
                     and baro_ok and not dead)
        reasons = tuple(PREFIX + r for r in reasons)
        return EstimatorStatus(
            t, attitude_ok, heading_ok, local_ok, global_ok, converged,
            reasons[0] if reasons else "", reasons, gps_ok, mag_ok, baro_ok, dead, gyro_ok, accel_ok, faults,
            (att.bx, att.by, att.bz), pos.eph, pos.epv)
