"""Typed data passed between firmware tasks (PX4's uORB topics), and the bus that holds the latest of each.

Frames and units are in the field names: world NED, body FRD, quaternions scalar-first
(w, x, y, z), SI units unless the name says otherwise. Every topic is a frozen, slotted
dataclass (``@topic``): a task publishes a new instance (``bus.estimate = Estimate(...)``), it
never changes one it received. Which task reads and writes which topic is declared in
``fcu/tasks.py`` (and checked by tests/fcu/test_tasks.py).
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, fields

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

NAN = float("nan")
_Q_LEVEL: Quat = (1.0, 0.0, 0.0, 0.0)
_ZERO: Vec3 = (0.0, 0.0, 0.0)

# HIL_SENSOR.fields_updated bits (MAVLink HIL_SENSOR_UPDATED_FLAGS)
ACCEL_BITS = 0x7
GYRO_BITS = 0x38
MAG_BITS = 0x1C0
BARO_BITS = 0x1A00  # abs pressure, pressure alt, temperature
RESET_BIT = 1 << 31


def topic(cls):
    """``@dataclass(frozen=True, slots=True)`` with a constructor twice as fast: it fills the slots
    through their descriptors instead of the frozen class's ``object.__setattr__`` per field
    (an `Estimate`: 1.35 us against 2.8). The signature, the defaults, ``replace``, ``fields``,
    equality, hashing, pickling and the refusal to change a field are the dataclass's own."""
    cls = dataclass(frozen=True, slots=True, init=False)(cls)  # the constructor is ours, below
    ns, params, body = {}, [], []
    for f in fields(cls):
        ns[f"_set_{f.name}"] = cls.__dict__[f.name].__set__
        if f.default is MISSING:
            params.append(f.name)
        else:
            ns[f"_default_{f.name}"] = f.default
            params.append(f"{f.name}=_default_{f.name}")
        body.append(f"    _set_{f.name}(self, {f.name})\n")
    exec(f"def __init__(self, {', '.join(params)}):\n" + ("".join(body) or "    pass\n"), ns)
    init = ns["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    cls.__init__ = init
    return cls


# -- inputs: what the links deliver ------------------------------------------------------------
@topic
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


@topic
class SensorTimes:
    """When the magnetometer and the barometer last delivered (vehicle time; -1: never)."""

    mag_us: int = -1
    baro_us: int = -1


@topic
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


@topic
class BatterySample:
    """Battery voltage/current as measured (BATTERY_STATUS from the sim's power module)."""

    time_us: int
    voltage_v: float
    current_a: float


@topic
class ManualControl:
    """Pilot sticks (MANUAL_CONTROL), normalized: x pitch fwd +, y roll right +, z throttle 0..1, r yaw right +."""

    time_us: int
    x: float
    y: float
    z: float
    r: float


@topic
class FollowTargetSample:
    """The latest FOLLOW_TARGET position report of the target (MAVSDK follow_me, a GCS's own GPS), as received.

    `time_us` is the vehicle time it arrived (as PX4 stamps it on reception); `count` counts the
    reports, so a consumer sees every new one. Velocity is NED; NaN where the target did not say.
    """

    time_us: int = -1
    count: int = 0
    lat_deg: float = NAN
    lon_deg: float = NAN
    alt_amsl_m: float = NAN
    vel_ned_m_s: Vec3 = (NAN, NAN, NAN)


@topic
class OffboardSetpoint:
    """The latest external setpoint (a TrajectorySetpoint, or an attitude / rates setpoint) and when it came."""

    time_us: int = -1
    count: int = 0
    setpoint: object = None

    def fresh(self, t_us: int, timeout_s: float) -> bool:
        return self.time_us >= 0 and (t_us - self.time_us) <= timeout_s * 1e6


# -- estimator ------------------------------------------------------------------------------------
@topic
class Estimate:
    """The estimator's output: everything the controllers may use about the vehicle."""

    time_us: int = 0
    q_wxyz: Quat = _Q_LEVEL
    rates_frd_rad_s: Vec3 = _ZERO
    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    yaw_rad: float = 0.0
    pos_ned_m: Vec3 = _ZERO
    vel_ned_m_s: Vec3 = _ZERO
    accel_ned_m_s2: Vec3 = _ZERO
    # Reference (origin of the local NED frame), valid once global_valid.
    ref_lat_deg: float = 0.0
    ref_lon_deg: float = 0.0
    ref_alt_amsl_m: float = 0.0
    attitude_valid: bool = False
    local_valid: bool = False
    global_valid: bool = False
    dist_bottom_m: float = 0.0  # distance to the ground
    eph_m: float = 99.0
    epv_m: float = 99.0


@topic
class BatteryState:
    """The battery as the firmware estimates it (PX4 battery_status)."""

    valid: bool = False
    voltage_v: float = NAN
    current_a: float = 0.0
    consumed_mah: float = 0.0
    remaining: float = 1.0  # 0..1
    time_us: int = -1


# -- commander ------------------------------------------------------------------------------------
@topic
class Home:
    """The home position (PX4 home_position); `version` counts the times it was set."""

    valid: bool = False
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_amsl_m: float = 0.0
    pos_ned_m: Vec3 = _ZERO
    yaw_rad: float = 0.0
    version: int = 0


@topic
class VehicleStatus:
    """What the commander decided (PX4 vehicle_status + vehicle_land_detected + the health report).

    Published whenever one of these changes (a command, a failsafe, the land detector) and at
    every commander tick.
    """

    time_us: int = 0
    armed: bool = False
    armed_since_us: int = -1
    mode_name: str = ""
    custom_mode: int = 0
    auto: bool = False            # an autonomous mode (base_mode AUTO_ENABLED)
    manual_input: bool = False    # the pilot's sticks fly it (base_mode MANUAL_INPUT_ENABLED)
    in_mission: bool = False      # the mission mode (MISSION_CURRENT.mission_mode)
    landed: bool = True
    landed_since_us: int = 0
    landed_state: int = 1         # MAV_LANDED_STATE
    failsafe: str | None = None
    terminated: bool = False
    prearm_ok: bool = False
    health: int = 0               # MAV_SYS_STATUS_SENSOR bits of what is healthy
    failure_flags: int = 0        # the failure detector's bits (PX4 failure_detector_status: roll 1, pitch 2)


@topic
class GeofenceStatus:
    """PX4 geofence_result: what the fence monitor found (fcu/commander/geofence.py)."""

    time_us: int = 0
    configured: bool = False      # a fence is uploaded, or GF_MAX_HOR_DIST / GF_MAX_VER_DIST is set
    action: int = 0               # GF_ACTION (0: nothing is checked)
    breached: bool = False
    max_dist_triggered: bool = False
    max_alt_triggered: bool = False
    custom_fence_triggered: bool = False
    breach_count: int = 0
    breach_time_us: int = 0       # when the last breach began


@topic
class StatusEvent:
    """A human-readable event for the ground (becomes a STATUSTEXT)."""

    time_us: int
    severity: int  # MAV_SEVERITY: 0 emergency .. 6 info
    text: str


# -- setpoints (PX4 topic in each docstring) -----------------------------------------------------
@topic
class TrajectorySetpoint:
    """PX4 trajectory_setpoint: what the flight modes ask of the position controller.

    NaN means "not controlled": position NaN + velocity set = velocity control, etc.
    """

    time_us: int = 0
    pos_ned_m: Vec3 = (NAN, NAN, NAN)
    vel_ned_m_s: Vec3 = (NAN, NAN, NAN)
    acc_ned_m_s2: Vec3 = (NAN, NAN, NAN)
    yaw_rad: float = NAN
    yawspeed_rad_s: float = NAN


@topic
class AttitudeSetpoint:
    """PX4 vehicle_attitude_setpoint: desired attitude and normalized thrust (body FRD;
    a multicopter's thrust_body is (0, 0, -collective), collective 0..1)."""

    time_us: int
    q_d_wxyz: Quat
    thrust_body: Vec3
    yaw_sp_move_rate_rad_s: float = 0.0  # yaw-rate feed-forward about the world z axis


@topic
class RatesSetpoint:
    """PX4 vehicle_rates_setpoint: body rates and normalized thrust."""

    time_us: int
    rates_frd_rad_s: Vec3
    thrust_body: Vec3


@topic
class TorqueThrustSetpoint:
    """PX4 vehicle_torque_setpoint + vehicle_thrust_setpoint, normalized (the allocator's
    input: unit torque is about the full differential authority, see fcu/control/mixer.py)."""

    time_us: int = 0
    torque_norm: Vec3 = _ZERO
    thrust_norm: float = 0.0  # collective, 0..1


@topic
class OrbitStatus:
    """PX4 orbit_status: the orbit being flown (ORBIT_EXECUTION_STATUS), published by the orbit mode each tick.

    `radius_m` is signed as MAVLink's: positive clockwise (seen from above), negative counter-clockwise.
    The centre is global; `alt_amsl_m` is the altitude the orbit is flown at.
    """

    time_us: int = -1
    radius_m: float = 0.0
    lat_deg: float = NAN
    lon_deg: float = NAN
    alt_amsl_m: float = NAN
    yaw_behaviour: int = 0


@topic
class ControlMode:
    """PX4 vehicle_control_mode, the part a multicopter needs: whether this tick's setpoint goes
    through the position controller (else the mode gave an attitude or rates setpoint)."""

    time_us: int = 0
    position_enabled: bool = True


@topic
class TakeoffStatus:
    """PX4's takeoff state (fcu/control/takeoff.py): DISARMED, GROUND (armed, idling) or FLIGHT."""

    time_us: int = 0
    state: int = 0
    armed_since_us: int = -1  # the arming this state belongs to


@topic
class ActuatorOutputs:
    """What the firmware sends to the motors (HIL_ACTUATOR_CONTROLS)."""

    time_us: int
    controls: tuple[float, ...]  # motor commands 0..1, PX4 motor order
    armed: bool
    lockstep: bool = True


@topic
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


@topic
class ObstacleDistance:
    """PX4 obstacle_distance: a range sensor's sectors (OBSTACLE_DISTANCE from the simulator), body FRD.
    distances_cm: 72 entries, max_distance_cm + 1 = nothing in range, 65535 = no sector there;
    sector i looks at angle_offset_deg + i * increment_deg from the nose (positive to the right)."""

    time_us: int = -1
    sensor_type: int = 0
    distances_cm: tuple = ()
    increment_deg: float = 0.0
    min_distance_cm: int = 0
    max_distance_cm: int = 0
    angle_offset_deg: float = 0.0
    frame: int = 0

    @property
    def valid(self) -> bool:
        return self.time_us >= 0


IDLE_OUTPUTS = ActuatorOutputs(0, (0.0, 0.0, 0.0, 0.0), False)


class Bus:
    """The latest instance of every topic (PX4's uORB, one instance each): tasks read and publish here."""

    __slots__ = ("sensor", "sensor_combined", "sensor_times", "gps", "truth", "manual_control", "offboard_setpoint",
                 "follow_target", "estimate", "estimator_status", "battery", "home", "vehicle_status",
                 "geofence_status", "control_mode", "trajectory_setpoint", "attitude_setpoint", "takeoff_status",
                 "torque_setpoint", "rates_setpoint", "actuator_outputs", "orbit_status", "obstacle_distance")

    def __init__(self):
        self.sensor: SensorSample | None = None
        self.sensor_combined: SensorSample | None = None  # the sample with the calibration applied (PX4 sensor_combined)
        self.sensor_times = SensorTimes()
        self.gps: GpsSample | None = None
        self.truth = None  # HIL_STATE_QUATERNION (debug only: --truth, and logs)
        self.manual_control = ManualControl(-1, 0.0, 0.0, 0.5, 0.0)
        self.offboard_setpoint = OffboardSetpoint()
        self.follow_target = FollowTargetSample()  # FOLLOW_TARGET reports (the follow-target mode reads them)
        self.estimate = Estimate()
        self.estimator_status = None  # EstimatorStatus (fcu/estimator/estimator.py)
        self.battery = BatteryState()
        self.home = Home()
        self.vehicle_status = VehicleStatus()
        self.geofence_status = GeofenceStatus()
        self.control_mode = ControlMode()
        self.trajectory_setpoint = TrajectorySetpoint()
        self.attitude_setpoint: AttitudeSetpoint | RatesSetpoint | None = None
        self.takeoff_status = TakeoffStatus()
        self.torque_setpoint = TorqueThrustSetpoint()
        self.rates_setpoint: RatesSetpoint | None = None  # what the attitude law asks of the rate loop
        self.actuator_outputs = IDLE_OUTPUTS
        self.orbit_status = OrbitStatus()  # what the orbit mode flies (ORBIT_EXECUTION_STATUS)
        self.obstacle_distance = ObstacleDistance()  # the range sensor (OBSTACLE_DISTANCE from the simulator)
