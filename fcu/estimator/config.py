"""The estimator's tuning as a plain, frozen value: built from parameters once, read by the core.

Every field comes from one parameter in ``fcu/params/defs/ekf.py`` (the single source of the
defaults), converted to SI units here; the core never sees the registry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

# GPS check bits (PX4's EKF2_GPS_CHECK numbering)
GPS_CHECK_NSATS = 1 << 0
GPS_CHECK_EPH = 1 << 2
GPS_CHECK_EPV = 1 << 3


@dataclass(frozen=True, slots=True)
class EstimatorConfig:
    w_acc: float                 # ATT_W_ACC, 1/s
    w_mag: float                 # ATT_W_MAG, 1/s
    w_gyro_bias: float           # ATT_W_GYRO_BIAS, 1/s
    bias_max_rad_s: float        # ATT_BIAS_MAX
    mag_decl_rad: float          # ATT_MAG_DECL (deg -> rad)
    acc_comp: bool               # ATT_ACC_COMP
    acc_noise: float             # EKF2_ACC_NOISE, m/s^2
    acc_bias_noise: float        # EKF2_ACC_B_NOISE, m/s^3
    gps_pos_noise_m: float       # EKF2_GPS_P_NOISE
    gps_vel_noise_m_s: float     # EKF2_GPS_V_NOISE
    baro_noise_m: float          # EKF2_BARO_NOISE
    gps_pos_gate: float          # EKF2_GPS_P_GATE, SD
    gps_vel_gate: float          # EKF2_GPS_V_GATE, SD
    baro_gate: float             # EKF2_BARO_GATE, SD
    gps_check: int               # EKF2_GPS_CHECK bitmask
    req_eph_m: float             # EKF2_REQ_EPH
    req_epv_m: float             # EKF2_REQ_EPV
    req_nsats: int               # EKF2_REQ_NSATS
    req_gps_good_s: float        # EKF2_REQ_GPS_H
    noaid_timeout_s: float       # EKF2_NOAID_TOUT (us -> s)

    @classmethod
    def from_params(cls, params) -> "EstimatorConfig":
        """From anything indexable by parameter name: a ParamRegistry or a plain dict."""
        values = {}
        for f in fields(cls):
            name, convert = _SOURCES[f.name]
            values[f.name] = convert(params[name])
        return cls(**values)

    @classmethod
    def default(cls) -> "EstimatorConfig":
        """The parameter defaults as the registry stores them (float32), without a registry."""
        from fcuemu.fcu.params.registry import all_definitions

        return cls.from_params({name: d.check(d.default) for name, d in all_definitions().items()})


_SOURCES = {
    "w_acc": ("ATT_W_ACC", float),
    "w_mag": ("ATT_W_MAG", float),
    "w_gyro_bias": ("ATT_W_GYRO_BIAS", float),
    "bias_max_rad_s": ("ATT_BIAS_MAX", float),
    "mag_decl_rad": ("ATT_MAG_DECL", math.radians),
    "acc_comp": ("ATT_ACC_COMP", bool),
    "acc_noise": ("EKF2_ACC_NOISE", float),
    "acc_bias_noise": ("EKF2_ACC_B_NOISE", float),
    "gps_pos_noise_m": ("EKF2_GPS_P_NOISE", float),
    "gps_vel_noise_m_s": ("EKF2_GPS_V_NOISE", float),
    "baro_noise_m": ("EKF2_BARO_NOISE", float),
    "gps_pos_gate": ("EKF2_GPS_P_GATE", float),
    "gps_vel_gate": ("EKF2_GPS_V_GATE", float),
    "baro_gate": ("EKF2_BARO_GATE", float),
    "gps_check": ("EKF2_GPS_CHECK", int),
    "req_eph_m": ("EKF2_REQ_EPH", float),
    "req_epv_m": ("EKF2_REQ_EPV", float),
    "req_nsats": ("EKF2_REQ_NSATS", int),
    "req_gps_good_s": ("EKF2_REQ_GPS_H", float),
    "noaid_timeout_s": ("EKF2_NOAID_TOUT", lambda v: v * 1e-6),
}

PARAM_NAMES = tuple(name for name, _ in _SOURCES.values())
