"""Typed data passed between firmware tasks (PX4's uORB topics, in spirit).

Frames and units are in the field names: world NED, body FRD, quaternions
scalar-first (w, x, y, z), SI units unless the name says otherwise.
Topics are plain slotted dataclasses; a task publishes a new instance, it never
mutates one it received.
"""

from __future__ import annotations

from dataclasses import dataclass

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

# HIL_SENSOR.fields_updated bits (MAVLink HIL_SENSOR_UPDATED_FLAGS)
ACCEL_BITS = 0x7
GYRO_BITS = 0x38
MAG_BITS = 0x1C0
BARO_BITS = 0x1A00  # abs pressure, pressure alt, temperature
RESET_BIT = 1 << 31


@dataclass(slots=True)
class SensorSample:
    """One HIL_SENSOR message, as the firmware sees it (float32 on the wire)."""

    time_us: int
    accel_frd_m_s2: Vec3
    gyro_frd_rad_s: Vec3
    mag_frd_gauss: Vec3
    baro_pressure_hpa: float
    baro_alt_m: float
    temperature_c: float
    fields_updated: int


@dataclass(slots=True)
class GpsSample:
    """One HIL_GPS message."""

    time_us: int
    fix_type: int
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    eph_m: float
    epv_m: float
    vel_ned_m_s: Vec3
    satellites: int


@dataclass(slots=True)
class BatterySample:
    """Battery voltage/current as measured (BATTERY_STATUS from the sim's power module)."""

    time_us: int
    voltage_v: float
    current_a: float


@dataclass(slots=True)
class Estimate:
    """The estimator's output: everything the controllers may use about the vehicle."""

    time_us: int
    q_wxyz: Quat
    rates_frd_rad_s: Vec3
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    accel_ned_m_s2: Vec3 = (0.0, 0.0, 0.0)
    # Reference (origin of the local NED frame), valid once global_valid.
    ref_lat_deg: float = 0.0
    ref_lon_deg: float = 0.0
    ref_alt_amsl_m: float = 0.0
    attitude_valid: bool = False
    local_valid: bool = False
    global_valid: bool = False
    # Height of the local origin above mean sea level and distance to ground.
    dist_bottom_m: float = 0.0
    eph_m: float = 99.0
    epv_m: float = 99.0


@dataclass(slots=True)
class ActuatorOutputs:
    """What the firmware sends to the motors (HIL_ACTUATOR_CONTROLS)."""

    time_us: int
    controls: tuple[float, ...]  # motor commands 0..1, PX4 motor order
    armed: bool
    lockstep: bool = True


NAN = float("nan")


@dataclass(slots=True)
class TrajectorySetpoint:
    """What the flight modes ask of the position controller (PX4's trajectory_setpoint).

    NaN means "not controlled": position NaN + velocity set = velocity control, etc.
    """

    time_us: int = 0
    pos_ned_m: Vec3 = (NAN, NAN, NAN)
    vel_ned_m_s: Vec3 = (NAN, NAN, NAN)
    acc_ned_m_s2: Vec3 = (NAN, NAN, NAN)
    yaw_rad: float = NAN
    yawspeed_rad_s: float = NAN


@dataclass(slots=True)
class ManualControl:
    """Pilot sticks (MANUAL_CONTROL), normalized: x pitch fwd +, y roll right +, z throttle 0..1, r yaw right +."""

    time_us: int
    x: float
    y: float
    z: float
    r: float


@dataclass(slots=True)
class StatusEvent:
    """A human-readable event for the ground (becomes a STATUSTEXT)."""

    time_us: int
    severity: int  # MAV_SEVERITY: 0 emergency .. 6 info
    text: str


# --- control setpoints (appended by the control-laws work; PX4 topic in each docstring) ---
# (the position controller's input is TrajectorySetpoint above)


@dataclass(slots=True)
class AttitudeSetpoint:
    """PX4 vehicle_attitude_setpoint: desired attitude and normalized thrust (body FRD;
    a multicopter's thrust_body is (0, 0, -collective), collective 0..1)."""

    time_us: int
    q_d_wxyz: Quat
    thrust_body: Vec3
    yaw_sp_move_rate_rad_s: float = 0.0  # yaw-rate feed-forward about the world z axis


@dataclass(slots=True)
class RatesSetpoint:
    """PX4 vehicle_rates_setpoint: body rates and normalized thrust."""

    time_us: int
    rates_frd_rad_s: Vec3
    thrust_body: Vec3


@dataclass(slots=True)
class TorqueThrustSetpoint:
    """PX4 vehicle_torque_setpoint + vehicle_thrust_setpoint, normalized (the allocator's
    input: unit torque is about the full differential authority, see fcu/control/mixer.py)."""

    time_us: int
    torque_norm: Vec3
    thrust_norm: Vec3


@dataclass(slots=True)
class AllocatorStatus:
    """PX4 control_allocator_status: what the allocation could not deliver."""

    time_us: int
    torque_achieved: bool
    unallocated_torque: Vec3           # normalized, setpoint - allocated
    thrust_achieved: bool
    unallocated_thrust: float
    saturation_positive: tuple[bool, bool, bool]   # per axis: more is impossible
    saturation_negative: tuple[bool, bool, bool]   # per axis: less is impossible
    actuator_saturation: tuple[int, ...] = ()       # per motor: +1 upper, -1 lower, 0 none
