"""What goes into a ULog: PX4's topic names, field names, types and units, built from the firmware's topics.

Each `LoggedTopic` names the Bus slot it comes from, its PX4 fields (type, name, array
length; the subset of PX4's msg/*.msg a flight review needs, in PX4's order and units:
SI, NED, FRD, quaternions w-first, latitude/longitude in degrees), the logging interval
(vehicle time, as PX4's default logging profile), and how one instance becomes the
fields' values. A topic is written when its interval has passed and the Bus holds a new
instance. `listener` in the MAVLink shell prints the same records.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from fcuemu.iolib.wire import PX4_MODES

from ..topics import AttitudeSetpoint

NAN = float("nan")

# PX4 vehicle_status.nav_state (NAVIGATION_STATE_*) by flight mode name.
NAV_STATE = {"MANUAL": 0, "ALTCTL": 1, "POSCTL": 2, "AUTO.MISSION": 3, "AUTO.LOITER": 4, "AUTO.RTL": 5, "ACRO": 10,
             "TERMINATION": 13, "OFFBOARD": 14, "STABILIZED": 15, "AUTO.TAKEOFF": 17, "AUTO.LAND": 18,
             "AUTO.FOLLOW_TARGET": 19, "AUTO.PRECLAND": 20, "POSCTL.ORBIT": 21}
assert set(NAV_STATE) <= set(PX4_MODES)


@dataclass(frozen=True)
class LoggedTopic:
    name: str            # PX4's topic name
    slot: str            # the Bus slot it is built from
    interval_ms: int     # 0: every new instance
    fields: tuple        # (type, name, count)
    build: Callable      # (obj, t_us, ctx) -> tuple of values in field order (arrays flattened), or None


def _f(*spec):
    """'float x', 'float[4] q' ... -> (type, name, count) triples."""
    out = []
    for s in spec:
        t, name = s.split()
        n = 1
        if "[" in t:
            t, n = t[:-1].split("[")
            n = int(n)
        out.append((t, name, n))
    return tuple(out)


def _sensor_combined(s, t, ctx):
    return (s.time_us, *s.gyro_frd_rad_s, 4000, 0, *s.accel_frd_m_s2, 4000, 0, 0, ctx.cal_count, ctx.cal_count)


def _attitude(e, t, ctx):
    if not e.attitude_valid:
        return None
    return (e.time_us, e.time_us, *e.q_wxyz, 1.0, 0.0, 0.0, 0.0, 0)


def _local_position(e, t, ctx):
    if e.time_us == 0:
        return None
    x, y, z = e.pos_ned_m
    vx, vy, vz = e.vel_ned_m_s
    ax, ay, az = e.accel_ned_m_s2
    lv, gv = e.local_valid, e.global_valid
    return (e.time_us, e.time_us, lv, lv, lv, lv, x, y, z, 0.0, 0.0, 0, 0.0, 0, vx, vy, vz, vz, 0.0, 0.0, 0, 0.0, 0,
            ax, ay, az, e.yaw_rad, 0.0, 0, e.attitude_valid, gv, gv, e.time_us if gv else 0,
            e.ref_lat_deg, e.ref_lon_deg, e.ref_alt_amsl_m, e.dist_bottom_m, lv, e.eph_m, e.epv_m, 0.3, 0.3, False,
            NAN, NAN, NAN, NAN)


def _global_position(e, t, ctx):
    if not e.global_valid:
        return None
    lat, lon, alt = ctx.frame.to_global(e, e.pos_ned_m)
    return (e.time_us, e.time_us, lat, lon, alt, alt, 0.0, 0, 0, e.eph_m, e.epv_m, e.ref_alt_amsl_m, True, False)


def _actuator_outputs(a, t, ctx):
    c = a.controls
    return (a.time_us, len(c), *c, *([0.0] * (16 - len(c))))


def _vehicle_status(v, t, ctx):
    return (v.time_us, max(0, v.armed_since_us) if v.armed else 0, 0, 2 if v.armed else 1,
            NAV_STATE.get(v.mode_name, 0), NAV_STATE.get(v.mode_name, 0), v.failsafe is not None, 0, 1, False, 2,
            ctx.sysid, 1, v.prearm_ok, ctx.calibrating)


def _manual_control(mc, t, ctx):
    valid = mc.time_us >= 0
    if not valid:
        return None
    return (t, mc.time_us, True, 2, mc.y, mc.x, mc.r, 2.0 * mc.z - 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, 0)


def _battery(b, t, ctx):
    if not b.valid:
        return None
    return (t, True, b.voltage_v, b.current_a, b.current_a, b.consumed_mah, b.remaining, 1.0, NAN, NAN,
            ctx.cells, 0, 0, 0, 0)


def _attitude_setpoint(sp, t, ctx):
    if not isinstance(sp, AttitudeSetpoint):
        return None
    return (sp.time_us, sp.yaw_sp_move_rate_rad_s, *sp.q_d_wxyz, *sp.thrust_body, False, False)


def _rates_setpoint(sp, t, ctx):
    if sp is None:
        return None
    return (sp.time_us, *sp.rates_frd_rad_s, *sp.thrust_body, False)


def _position_setpoint(sp, t, ctx):
    if sp.time_us == 0:
        return None
    return (sp.time_us, *sp.pos_ned_m, *sp.vel_ned_m_s, *sp.acc_ned_m_s2, NAN, NAN, NAN, sp.yaw_rad, sp.yawspeed_rad_s)


def _gps(g, t, ctx):
    vn, ve, vd = g.vel_ned_m_s
    return (g.time_us, g.time_us, 1, g.lat_deg, g.lon_deg, g.alt_amsl_m, g.alt_amsl_m, 0.3, 0.5, g.fix_type,
            g.eph_m, g.epv_m, 0.8, 1.0, math.hypot(vn, ve), vn, ve, vd, math.atan2(ve, vn), True,
            ctx.utc_us(g.time_us), g.satellites)


def _home(h, t, ctx):
    if not h.valid:
        return None
    x, y, z = h.pos_ned_m
    return (t, h.lat_deg, h.lon_deg, h.alt_amsl_m, x, y, z, h.yaw_rad, True, True, True, False, h.version)


def _land_detected(v, t, ctx):
    return (v.time_us, v.landed, v.landed, False)


TOPICS: tuple[LoggedTopic, ...] = (
    LoggedTopic("sensor_combined", "sensor_combined", 0, _f(
        "uint64_t timestamp", "float[3] gyro_rad", "uint32_t gyro_integral_dt", "int32_t accelerometer_timestamp_relative",
        "float[3] accelerometer_m_s2", "uint32_t accelerometer_integral_dt", "uint8_t accelerometer_clipping",
        "uint8_t gyro_clipping", "uint8_t accel_calibration_count", "uint8_t gyro_calibration_count"),
        _sensor_combined),
    LoggedTopic("vehicle_attitude", "estimate", 20, _f(
        "uint64_t timestamp", "uint64_t timestamp_sample", "float[4] q", "float[4] delta_q_reset",
        "uint8_t quat_reset_counter"), _attitude),
    LoggedTopic("vehicle_local_position", "estimate", 20, _f(
        "uint64_t timestamp", "uint64_t timestamp_sample", "bool xy_valid", "bool z_valid", "bool v_xy_valid",
        "bool v_z_valid", "float x", "float y", "float z", "float[2] delta_xy", "uint8_t xy_reset_counter",
        "float delta_z", "uint8_t z_reset_counter", "float vx", "float vy", "float vz", "float z_deriv",
        "float[2] delta_vxy", "uint8_t vxy_reset_counter", "float delta_vz", "uint8_t vz_reset_counter", "float ax",
        "float ay", "float az", "float heading", "float delta_heading", "uint8_t heading_reset_counter",
        "bool heading_good_for_control", "bool xy_global", "bool z_global", "uint64_t ref_timestamp",
        "double ref_lat", "double ref_lon", "float ref_alt", "float dist_bottom", "bool dist_bottom_valid",
        "float eph", "float epv", "float evh", "float evv", "bool dead_reckoning", "float vxy_max", "float vz_max",
        "float hagl_min", "float hagl_max"), _local_position),
    LoggedTopic("vehicle_global_position", "estimate", 100, _f(
        "uint64_t timestamp", "uint64_t timestamp_sample", "double lat", "double lon", "float alt",
        "float alt_ellipsoid", "float delta_alt", "uint8_t lat_lon_reset_counter", "uint8_t alt_reset_counter",
        "float eph", "float epv", "float terrain_alt", "bool terrain_alt_valid", "bool dead_reckoning"),
        _global_position),
    LoggedTopic("actuator_outputs", "actuator_outputs", 20, _f(
        "uint64_t timestamp", "uint32_t noutputs", "float[16] output"), _actuator_outputs),
    LoggedTopic("vehicle_status", "vehicle_status", 100, _f(
        "uint64_t timestamp", "uint64_t armed_time", "uint64_t takeoff_time", "uint8_t arming_state",
        "uint8_t nav_state", "uint8_t nav_state_user_intention", "bool failsafe", "uint8_t hil_state",
        "uint8_t vehicle_type", "bool is_vtol", "uint8_t system_type", "uint8_t system_id", "uint8_t component_id",
        "bool pre_flight_checks_pass", "bool calibration_enabled"), _vehicle_status),
    LoggedTopic("vehicle_land_detected", "vehicle_status", 100, _f(
        "uint64_t timestamp", "bool landed", "bool ground_contact", "bool in_ground_effect"), _land_detected),
    LoggedTopic("manual_control_setpoint", "manual_control", 50, _f(
        "uint64_t timestamp", "uint64_t timestamp_sample", "bool valid", "uint8_t data_source", "float roll",
        "float pitch", "float yaw", "float throttle", "float flaps", "float aux1", "float aux2", "float aux3",
        "float aux4", "float aux5", "float aux6", "bool sticks_moving", "uint16_t buttons"), _manual_control),
    LoggedTopic("battery_status", "battery", 200, _f(
        "uint64_t timestamp", "bool connected", "float voltage_v", "float current_a", "float current_average_a",
        "float discharged_mah", "float remaining", "float scale", "float time_remaining_s", "float temperature",
        "uint8_t cell_count", "uint8_t source", "uint8_t priority", "uint16_t capacity", "uint8_t warning"),
        _battery),
    LoggedTopic("vehicle_attitude_setpoint", "attitude_setpoint", 20, _f(
        "uint64_t timestamp", "float yaw_sp_move_rate", "float[4] q_d", "float[3] thrust_body", "bool reset_integral",
        "bool fw_control_yaw_wheel"), _attitude_setpoint),
    LoggedTopic("vehicle_rates_setpoint", "rates_setpoint", 20, _f(
        "uint64_t timestamp", "float roll", "float pitch", "float yaw", "float[3] thrust_body", "bool reset_integral"),
        _rates_setpoint),
    LoggedTopic("vehicle_local_position_setpoint", "trajectory_setpoint", 20, _f(
        "uint64_t timestamp", "float x", "float y", "float z", "float vx", "float vy", "float vz",
        "float[3] acceleration", "float[3] thrust", "float yaw", "float yawspeed"), _position_setpoint),
    LoggedTopic("vehicle_gps_position", "gps", 100, _f(
        "uint64_t timestamp", "uint64_t timestamp_sample", "uint32_t device_id", "double latitude_deg",
        "double longitude_deg", "double altitude_msl_m", "double altitude_ellipsoid_m", "float s_variance_m_s",
        "float c_variance_rad", "uint8_t fix_type", "float eph", "float epv", "float hdop", "float vdop",
        "float vel_m_s", "float vel_n_m_s", "float vel_e_m_s", "float vel_d_m_s", "float cog_rad",
        "bool vel_ned_valid", "uint64_t time_utc_usec", "uint8_t satellites_used"), _gps),
    LoggedTopic("home_position", "home", 500, _f(
        "uint64_t timestamp", "double lat", "double lon", "float alt", "float x", "float y", "float z", "float yaw",
        "bool valid_alt", "bool valid_hpos", "bool valid_lpos", "bool manual_home", "uint32_t update_count"), _home),
)
BY_NAME = {t.name: t for t in TOPICS}
SLOTS = tuple(sorted({t.slot for t in TOPICS}))  # the Bus slots the logger reads


@dataclass
class Context:
    """What a record needs beyond its topic (set up by the logger)."""

    frame: object
    sysid: int = 1
    cells: int = 0
    cal_count: int = 0
    calibrating: bool = False
    utc_us: Callable = lambda t_us: 0


def record(topic: LoggedTopic, obj, t_us: int, ctx: Context) -> dict | None:
    """One instance as {field: value} (arrays as lists), for the shell's `listener`."""
    values = None if obj is None else topic.build(obj, t_us, ctx)
    if values is None:
        return None
    out, i = {}, 0
    for _, name, n in topic.fields:
        out[name] = list(values[i:i + n]) if n > 1 else values[i]
        i += n
    return out
