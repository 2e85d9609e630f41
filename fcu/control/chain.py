"""The whole control chain, wired: position -> attitude law -> (rate PID) -> allocation.

A convenience for the firmware's tasks, the tests and the bench; each stage can also be
used alone. ``ControlChain(params)`` builds every core from the registry and rebuilds the
gains (keeping integrator state) whenever ``params.version`` changes (``refresh()``,
called by each stage method). ATT_CTRL_MODE selects the attitude law::

    0  PX4:          AttitudeController -> rate setpoint -> RateController -> torque (normalized)
    1  Euler PID:    EulerPidController -> torque N m -> / torque_per_unit
    2  backstepping: BacksteppingController -> torque N m -> / torque_per_unit
    3  seed 001:     AnglePidController -> torque N m -> / torque_per_unit; ``collective`` divides
                     an attitude setpoint's thrust by the tilt (controller.m) unless it came
                     from the position controller

Rate setpoints from outside (acro, offboard rates) always go through the PX4 rate PID
(``rates``). The allocator's saturation flags of the previous ``mix`` are handed to the
integrating laws (anti-windup). Rotor speeds for the backstepping's gyroscopic term come
from the chain's own last outputs: ``w_i = u_i * VEH_W_MAX`` (thrust = CT u^2 means
w = u w_max), ``Omega_r = sum(sign(KM_i) w_i)`` (CCW positive).
"""

from __future__ import annotations

from .angle_pid import AnglePidController, AnglePidGains, tilt_thrust
from .attitude import (AttitudeController, AttitudeGains, BacksteppingController, BacksteppingGains,
                       EulerPidController, EulerPidGains)
from .mixer import Allocation, Mixer, MixerConfig
from .position import PositionController, PositionGains
from .rate import RateController, RateGains

MODE_PX4, MODE_EULER_PID, MODE_BACKSTEPPING, MODE_ANGLE_PID = 0, 1, 2, 3


class ControlChain:
    def __init__(self, params):
        self.params = params
        self._version = None
        self.position_ctrl = self.attitude_ctrl = self.rate_ctrl = None
        self.euler_ctrl = self.bs_ctrl = self.angle_ctrl = self.mixer = None
        self.mode = MODE_PX4
        self.w_max = 1.0
        self.rates_sp = (0.0, 0.0, 0.0)
        self.torque = (0.0, 0.0, 0.0)
        self.refresh()

    # -- parameters ---------------------------------------------------------------------------
    def refresh(self) -> bool:
        """Rebuild gains if the registry changed; True if it did. Raises AllocationError (and
        keeps the previous allocation) if the new rotor geometry is unusable."""
        p = self.params
        if p.version == self._version:
            return False
        alloc = Allocation(MixerConfig.from_params(p))
        if self.mixer is None:
            self.position_ctrl = PositionController(PositionGains.from_params(p))
            self.attitude_ctrl = AttitudeController(AttitudeGains.from_params(p))
            self.rate_ctrl = RateController(RateGains.from_params(p))
            self.euler_ctrl = EulerPidController(EulerPidGains.from_params(p))
            self.bs_ctrl = BacksteppingController(BacksteppingGains.from_params(p))
            self.angle_ctrl = AnglePidController(AnglePidGains.from_params(p))
            self.mixer = Mixer(alloc)
        else:
            self.position_ctrl.set_gains(PositionGains.from_params(p))
            self.attitude_ctrl.set_gains(AttitudeGains.from_params(p))
            self.rate_ctrl.set_gains(RateGains.from_params(p))
            self.euler_ctrl.set_gains(EulerPidGains.from_params(p))
            self.bs_ctrl.set_gains(BacksteppingGains.from_params(p))
            self.angle_ctrl.set_gains(AnglePidGains.from_params(p))
            u, sp, sn = self.mixer.u, self.mixer.sat_pos, self.mixer.sat_neg
            self.mixer.set_allocation(alloc)
            if len(u) == alloc.n:
                self.mixer.u, self.mixer.sat_pos, self.mixer.sat_neg = u, sp, sn
        mode = int(p["ATT_CTRL_MODE"])
        if mode != self.mode:
            self.reset()
        self.mode = mode
        self.w_max = p["VEH_W_MAX"]
        self._version = p.version
        return True

    def reset(self) -> None:
        """Zero every integrator (disarmed, mode change)."""
        for c in (self.position_ctrl, self.rate_ctrl, self.euler_ctrl, self.bs_ctrl, self.angle_ctrl):
            c.reset()

    # -- stages --------------------------------------------------------------------------------
    def position(self, sp, est, dt: float, flying: bool = True):
        """TrajectorySetpoint + Estimate -> AttitudeSetpoint (None: invalid setpoint)."""
        if self.params.version != self._version:
            self.refresh()
        return self.position_ctrl.update(sp, est, dt, flying)

    def attitude(self, att_sp, est, dt: float, landed: bool = False):
        """AttitudeSetpoint + Estimate -> normalized torque (roll, pitch, yaw)."""
        if self.params.version != self._version:
            self.refresh()
        mode = self.mode
        mx = self.mixer
        if mode == MODE_PX4:
            r = self.attitude_ctrl.update(est.q_wxyz, att_sp.q_d_wxyz, att_sp.yaw_sp_move_rate_rad_s)
            self.rates_sp = r
            rc = self.rate_ctrl
            rc.sat_pos, rc.sat_neg = mx.sat_pos, mx.sat_neg
            t = rc.update(r, est.rates_frd_rad_s, dt, landed)
        else:
            euler = (est.roll_rad, est.pitch_rad, est.yaw_rad)
            if mode == MODE_EULER_PID or mode == MODE_ANGLE_PID:
                ec = self.euler_ctrl if mode == MODE_EULER_PID else self.angle_ctrl
                ec.sat_pos, ec.sat_neg = mx.sat_pos, mx.sat_neg
                tn = ec.update(att_sp.q_d_wxyz, euler, est.rates_frd_rad_s, dt,
                               att_sp.yaw_sp_move_rate_rad_s, landed)
            else:
                tn = self.bs_ctrl.update(att_sp.q_d_wxyz, euler, est.rates_frd_rad_s,
                                         self.omega_r(), att_sp.yaw_sp_move_rate_rad_s)
            k = mx.alloc.torque_per_unit
            t = (tn[0] / k[0], tn[1] / k[1], tn[2] / k[2])
        self.torque = t
        return t

    def collective(self, att_sp, est, position_controlled: bool = True) -> float:
        """The collective thrust (0..1) of an attitude setpoint: as set, except for the seed 001
        law's own thrust rule (divided by the tilt) when the position controller did not set it."""
        if self.params.version != self._version:
            self.refresh()
        thrust = -att_sp.thrust_body[2]
        if self.mode == MODE_ANGLE_PID and not position_controlled:
            return tilt_thrust(thrust, est.roll_rad, est.pitch_rad)
        return thrust

    def rates(self, rates_sp, est, dt: float, landed: bool = False):
        """Body-rate setpoint (rad/s) + Estimate -> normalized torque (PX4 rate PID)."""
        if self.params.version != self._version:
            self.refresh()
        rc = self.rate_ctrl
        rc.sat_pos, rc.sat_neg = self.mixer.sat_pos, self.mixer.sat_neg
        self.rates_sp = tuple(rates_sp)
        t = rc.update(rates_sp, est.rates_frd_rad_s, dt, landed)
        self.torque = t
        return t

    def mix(self, torque, thrust: float, armed: bool = True):
        """Normalized torque + collective thrust (0..1) -> motor commands u (PX4 order)."""
        return self.mixer.mix(torque[0], torque[1], torque[2], thrust, armed)

    def omega_r(self) -> float:
        """Signed sum of rotor speeds (CCW positive, rad/s) from the last outputs."""
        u = self.mixer.u
        s = self.mixer.alloc.km_sign
        return self.w_max * sum(s[i] * u[i] for i in range(len(u)))

    def step(self, sp, est, dt: float, armed: bool = True, landed: bool = False,
             att_sp=None):
        """Whole chain for one step: TrajectorySetpoint -> motor commands. ``att_sp`` (optional)
        reuses an attitude setpoint instead of running the position controller (e.g. when
        position runs at a lower rate). Returns (u, attitude setpoint)."""
        if att_sp is None:
            att_sp = self.position(sp, est, dt, flying=not landed)
            if att_sp is None:
                return None, None
        t = self.attitude(att_sp, est, dt, landed)
        return self.mix(t, -att_sp.thrust_body[2], armed), att_sp
