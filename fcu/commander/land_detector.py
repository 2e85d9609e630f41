"""Multicopter land detector (PX4's MulticopterLandDetector, simplified).

Landed  = low collective thrust (below MPC_THR_MIN + 0.3 (MPC_THR_HOVER - MPC_THR_MIN), PX4's
          "low throttle"), |vz| < LNDMC_Z_VEL_MAX, horizontal
speed < LNDMC_XY_VEL_MAX, rotation < LNDMC_ROT_MAX, all for LNDMC_TRIG_TIME.
In air  = armed and either climbing (vz < -LNDMC_Z_VEL_MAX / 2 with thrust above
the low threshold), 0.3 m above the height where we were last on the ground, or - thrust
above the low threshold - moving as nothing on the ground moves: sinking faster than
LNDMC_Z_VEL_MAX or turning faster than LNDMC_ROT_MAX (PX4: no ground contact without low
thrust; a vehicle armed in flight is in the air at once).
Disarmed is always landed.
"""

from __future__ import annotations

import math

LOW_THRUST_FRACTION = 0.3  # of the range from MPC_THR_MIN to MPC_THR_HOVER


class LandDetector:
    def __init__(self, params):
        self.params = params
        self.landed = True
        self.maybe_since_us = None
        self.ground_z = None

    def update(self, t_us: int, armed: bool, est, thrust: float) -> bool:
        p = self.params
        low_thrust = p["MPC_THR_MIN"] + LOW_THRUST_FRACTION * (p["MPC_THR_HOVER"] - p["MPC_THR_MIN"])
        vn, ve, vd = est.vel_ned_m_s
        z = est.pos_ned_m[2]
        if not armed:
            self.landed = True
            self.maybe_since_us = None
            self.ground_z = z
            return True
        if self.landed:
            if self.ground_z is None:
                self.ground_z = z
            climbing = vd < -0.5 * p["LNDMC_Z_VEL_MAX"] and thrust > low_thrust
            rot_max = math.radians(p["LNDMC_ROT_MAX"])
            flying = thrust > low_thrust and (vd > p["LNDMC_Z_VEL_MAX"]
                                              or any(abs(w) > rot_max for w in est.rates_frd_rad_s))
            if climbing or flying or (self.ground_z - z) > 0.3:
                self.landed = False
                self.maybe_since_us = None
            return self.landed
        rot_max = math.radians(p["LNDMC_ROT_MAX"])
        # Without a horizontal position fix the horizontal velocity is dead reckoning: as PX4 does,
        # judge landing on the vertical axis and the rotation alone then.
        xy_quiet = math.hypot(vn, ve) < p["LNDMC_XY_VEL_MAX"] if est.local_valid else True
        quiet = (abs(vd) < p["LNDMC_Z_VEL_MAX"] and xy_quiet
                 and all(abs(w) < rot_max for w in est.rates_frd_rad_s))
        if quiet and thrust < low_thrust:
            if self.maybe_since_us is None:
                self.maybe_since_us = t_us
            elif t_us - self.maybe_since_us >= p["LNDMC_TRIG_TIME"] * 1e6:
                self.landed = True
                self.ground_z = z
        else:
            self.maybe_since_us = None
        return self.landed
