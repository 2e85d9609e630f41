"""Offboard setpoints from MAVLink -> fw.put_offboard(setpoint) (PX4's mavlink_receiver semantics).

SET_POSITION_TARGET_LOCAL_NED / SET_POSITION_TARGET_GLOBAL_INT -> TrajectorySetpoint:
each ignored component of type_mask becomes NaN ("not controlled"), as PX4 feeds its
trajectory_setpoint; the position controller needs per axis a position, velocity or
acceleration. Bits: 1/2/4 x/y/z, 8/16/32 vx/vy/vz, 64/128/256 ax/ay/az, 512 force (ignored,
as PX4: acceleration is acceleration), 1024 yaw, 2048 yaw rate. Yaw is absolute (rad, NED)
in every frame, as in PX4.

Frames (coordinate_frame), as PX4 treats them:
- LOCAL_NED (1): as given.
- LOCAL_OFFSET_NED (7): position relative to the current position; velocity/acceleration NED.
- BODY_NED (8), BODY_OFFSET_NED (9), BODY_FRD (12): position offset, velocity and acceleration
  in the heading frame (x forward, y right, z down; rotated by the current yaw), position
  relative to the current position. (MAVSDK's set_velocity_body uses BODY_NED.)
- GLOBAL_INT (5, AMSL), GLOBAL_RELATIVE_ALT_INT (6, above home), GLOBAL_TERRAIN_ALT_INT (11,
  above ground = above home on our flat ground), and the float-frame twins 0/3/10.
Other frames are refused (not fed to the vehicle) with a STATUSTEXT, at most one per second.

SET_ATTITUDE_TARGET -> AttitudeSetpoint (quaternion + thrust; body yaw rate as feed-forward
unless ignored) or, with the attitude ignored (bit 128), RatesSetpoint (body rates + thrust).
Bits 1/2/4 ignore roll/pitch/yaw rate, 64 ignore thrust (then hover thrust), 128 ignore attitude.
Thrust is normalized collective 0..1 (MAVSDK's thrust_value); body FRD thrust_body = (0, 0, -T).

A message whose type_mask sets nothing usable is dropped: it does not count as a live stream.
"""

from __future__ import annotations

import math

from ..topics import AttitudeSetpoint, RatesSetpoint, TrajectorySetpoint
from .dialect import mavlink as m

NAN = math.nan

# POSITION_TARGET_TYPEMASK
IGNORE_X, IGNORE_Y, IGNORE_Z = 1, 2, 4
IGNORE_VX, IGNORE_VY, IGNORE_VZ = 8, 16, 32
IGNORE_AX, IGNORE_AY, IGNORE_AZ = 64, 128, 256
FORCE_SET = 512
IGNORE_YAW, IGNORE_YAW_RATE = 1024, 2048
IGNORE_POS = IGNORE_X | IGNORE_Y | IGNORE_Z
IGNORE_VEL = IGNORE_VX | IGNORE_VY | IGNORE_VZ
IGNORE_ACC = IGNORE_AX | IGNORE_AY | IGNORE_AZ
# ATTITUDE_TARGET_TYPEMASK
IGNORE_ROLL_RATE, IGNORE_PITCH_RATE, IGNORE_BODY_YAW_RATE = 1, 2, 4
IGNORE_THRUST, IGNORE_ATTITUDE = 64, 128

LOCAL_NED = m.MAV_FRAME_LOCAL_NED
LOCAL_OFFSET_NED = m.MAV_FRAME_LOCAL_OFFSET_NED
BODY_FRAMES = frozenset((m.MAV_FRAME_BODY_NED, m.MAV_FRAME_BODY_OFFSET_NED, m.MAV_FRAME_BODY_FRD))
LOCAL_FRAMES = frozenset((LOCAL_NED, LOCAL_OFFSET_NED)) | BODY_FRAMES
GLOBAL_AMSL_FRAMES = frozenset((m.MAV_FRAME_GLOBAL, m.MAV_FRAME_GLOBAL_INT))
GLOBAL_REL_FRAMES = frozenset((m.MAV_FRAME_GLOBAL_RELATIVE_ALT, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                               m.MAV_FRAME_GLOBAL_TERRAIN_ALT, m.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT))


class SetpointError(ValueError):
    pass


def _pick(mask: int, bits, values):
    return tuple(NAN if mask & b else float(v) for b, v in zip(bits, values))


def _rot_yaw(v, yaw: float):
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])


def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _yaw_fields(mask: int, yaw: float, yaw_rate: float):
    y = NAN if mask & IGNORE_YAW or not math.isfinite(yaw) else float(yaw)
    yr = NAN if mask & IGNORE_YAW_RATE or not math.isfinite(yaw_rate) else float(yaw_rate)
    return y, yr


def _check_usable(pos, vel, acc) -> None:
    if all(v != v for v in pos + vel + acc):
        raise SetpointError("type_mask ignores position, velocity and acceleration")


def local_ned_setpoint(msg, t_us: int, est) -> TrajectorySetpoint:
    """SET_POSITION_TARGET_LOCAL_NED -> TrajectorySetpoint (NED, absolute)."""
    mask = msg.type_mask
    frame = msg.coordinate_frame
    if frame not in LOCAL_FRAMES:
        raise SetpointError(f"SET_POSITION_TARGET_LOCAL_NED frame {frame} not supported "
                            "(LOCAL_NED, LOCAL_OFFSET_NED, BODY_NED, BODY_OFFSET_NED, BODY_FRD)")
    pos = _pick(mask, (IGNORE_X, IGNORE_Y, IGNORE_Z), (msg.x, msg.y, msg.z))
    vel = _pick(mask, (IGNORE_VX, IGNORE_VY, IGNORE_VZ), (msg.vx, msg.vy, msg.vz))
    acc = _pick(mask, (IGNORE_AX, IGNORE_AY, IGNORE_AZ), (msg.afx, msg.afy, msg.afz))
    _check_usable(pos, vel, acc)
    if frame != LOCAL_NED:
        if frame in BODY_FRAMES:
            pos, vel, acc = _rot_yaw(pos, est.yaw_rad), _rot_yaw(vel, est.yaw_rad), _rot_yaw(acc, est.yaw_rad)
        pos = _add(pos, est.pos_ned_m)  # NaN stays NaN
    yaw, yaw_rate = _yaw_fields(mask, msg.yaw, msg.yaw_rate)
    return TrajectorySetpoint(t_us, pos, vel, acc, yaw, yaw_rate)


def global_int_setpoint(msg, t_us: int, est, home, frame) -> TrajectorySetpoint:
    """SET_POSITION_TARGET_GLOBAL_INT -> TrajectorySetpoint (local NED of the estimator's origin)."""
    mask = msg.type_mask
    kind = msg.coordinate_frame
    if kind not in GLOBAL_AMSL_FRAMES and kind not in GLOBAL_REL_FRAMES:
        raise SetpointError(f"SET_POSITION_TARGET_GLOBAL_INT frame {kind} not supported "
                            "(GLOBAL_INT, GLOBAL_RELATIVE_ALT_INT, GLOBAL_TERRAIN_ALT_INT)")
    pos = (NAN, NAN, NAN)
    if (mask & IGNORE_POS) != IGNORE_POS:
        if not est.global_valid:
            raise SetpointError("global setpoint needs a global position estimate")
        if kind in GLOBAL_REL_FRAMES:
            if not home.valid:
                raise SetpointError("relative-altitude setpoint needs a home position")
            alt = home.alt_amsl_m + msg.alt
        else:
            alt = msg.alt
        n, e, d = frame.to_local(est, msg.lat_int * 1e-7, msg.lon_int * 1e-7, alt)
        pos = (NAN if mask & IGNORE_X else n, NAN if mask & IGNORE_Y else e, NAN if mask & IGNORE_Z else d)
    vel = _pick(mask, (IGNORE_VX, IGNORE_VY, IGNORE_VZ), (msg.vx, msg.vy, msg.vz))
    acc = _pick(mask, (IGNORE_AX, IGNORE_AY, IGNORE_AZ), (msg.afx, msg.afy, msg.afz))
    _check_usable(pos, vel, acc)
    yaw, yaw_rate = _yaw_fields(mask, msg.yaw, msg.yaw_rate)
    return TrajectorySetpoint(t_us, pos, vel, acc, yaw, yaw_rate)


def attitude_setpoint(msg, t_us: int, hover_thrust: float):
    """SET_ATTITUDE_TARGET -> AttitudeSetpoint, or RatesSetpoint when the attitude is ignored."""
    mask = msg.type_mask
    thrust = hover_thrust if mask & IGNORE_THRUST else msg.thrust
    if not math.isfinite(thrust):
        raise SetpointError("SET_ATTITUDE_TARGET thrust is not a number")
    thrust = min(1.0, max(0.0, float(thrust)))
    thrust_body = (0.0, 0.0, -thrust)
    if not mask & IGNORE_ATTITUDE:
        w, x, y, z = msg.q
        n = math.sqrt(w * w + x * x + y * y + z * z)
        if not (n > 1e-3 and math.isfinite(n)):
            raise SetpointError("SET_ATTITUDE_TARGET quaternion is not a rotation")
        yaw_ff = 0.0 if mask & IGNORE_BODY_YAW_RATE or not math.isfinite(msg.body_yaw_rate) else msg.body_yaw_rate
        return AttitudeSetpoint(t_us, (w / n, x / n, y / n, z / n), thrust_body, float(yaw_ff))
    rates = (0.0 if mask & IGNORE_ROLL_RATE else msg.body_roll_rate,
             0.0 if mask & IGNORE_PITCH_RATE else msg.body_pitch_rate,
             0.0 if mask & IGNORE_BODY_YAW_RATE else msg.body_yaw_rate)
    if (mask & 7) == 7:
        raise SetpointError("SET_ATTITUDE_TARGET ignores both the attitude and the body rates")
    if not all(math.isfinite(r) for r in rates):
        raise SetpointError("SET_ATTITUDE_TARGET body rate is not a number")
    return RatesSetpoint(t_us, tuple(float(r) for r in rates), thrust_body)


class OffboardHandler:
    """Feeds the vehicle's offboard input; a refused message is reported (rate limited), never raised."""

    MESSAGES = ("SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT", "SET_ATTITUDE_TARGET")
    REPORT_EVERY_S = 1.0

    def __init__(self, fw, statustext):
        self.fw = fw
        self.statustext = statustext
        self.refused = 0
        self._last_report_us = None

    def handle(self, ep, msg) -> None:
        fw = self.fw
        t_us = fw.time_us
        t = msg.get_type()
        bus = fw.bus
        try:
            if t == "SET_POSITION_TARGET_LOCAL_NED":
                sp = local_ned_setpoint(msg, t_us, bus.estimate)
            elif t == "SET_POSITION_TARGET_GLOBAL_INT":
                sp = global_int_setpoint(msg, t_us, bus.estimate, bus.home, fw.frame)
            else:
                sp = attitude_setpoint(msg, t_us, fw.params["MPC_THR_HOVER"])
        except SetpointError as e:
            self.refused += 1
            if self._last_report_us is None or t_us - self._last_report_us >= self.REPORT_EVERY_S * 1e6:
                self._last_report_us = t_us
                self.statustext(4, f"Offboard setpoint ignored: {e}")
            return
        fw.put_offboard(sp)
