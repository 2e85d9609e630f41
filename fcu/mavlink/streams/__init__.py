"""Outgoing telemetry, one module per message: `fields(v)` translates firmware state into it.

Each module gives its message class (`CLASS`) and `fields(v)`, the constructor arguments in
pymavlink's order (None when it has nothing to say); `build(v)` is the pymavlink message made
of them. The telemetry task packs the streamed ones from their fields with the fast path
(iolib.fast.Encoder, byte-identical to pymavlink's packing; signed links go through pymavlink).

`v` is the VehicleInterface: v.bus (the firmware's topics), v.params, v.mission, v.frame,
v.time_us, v.time_boot_ms(), v.utc_us().
A module may return None when it has nothing to say (e.g. HOME_POSITION before home is set).
Default rates follow PX4's MAVLink modes: ONBOARD on the API link (API_BASE_PORT+i, what
mavsdk scripts see), NORMAL on the GCS link and extra endpoints. Rates are in
vehicle time, as PX4's are in its (lockstep) time.
"""

from __future__ import annotations

import importlib
import pkgutil

from ..dialect import mavlink



def builder(fields, cls):
    """`build(v)` for a stream module: its message from its fields (None: nothing to say)."""
    def build(v):
        f = fields(v)
        return None if f is None else cls(*f)
    return build


STREAMS = {}
for _info in pkgutil.iter_modules(__path__):
    _mod = importlib.import_module(f"{__name__}.{_info.name}")
    STREAMS[_mod.MSG] = _mod

MSG_IDS = {name: getattr(mavlink, f"MAVLINK_MSG_ID_{name}") for name in STREAMS}
NAMES_BY_ID = {i: n for n, i in MSG_IDS.items()}

# Hz; from PX4's mavlink_main.cpp (MAVLINK_MODE_ONBOARD / MAVLINK_MODE_NORMAL).
ONBOARD_RATES = {
    "HEARTBEAT": 1.0, "SYS_STATUS": 5.0, "EXTENDED_SYS_STATE": 5.0, "ATTITUDE": 100.0,
    "ATTITUDE_QUATERNION": 50.0, "GLOBAL_POSITION_INT": 50.0, "LOCAL_POSITION_NED": 30.0,
    "HIGHRES_IMU": 50.0, "ALTITUDE": 10.0, "VFR_HUD": 10.0, "GPS_RAW_INT": 5.0, "SYSTEM_TIME": 1.0,
    "HOME_POSITION": 0.5, "BATTERY_STATUS": 0.5, "SERVO_OUTPUT_RAW": 10.0, "MISSION_CURRENT": 1.0,
    "POSITION_TARGET_LOCAL_NED": 10.0, "ATTITUDE_TARGET": 10.0, "FENCE_STATUS": 1.0, "ORBIT_EXECUTION_STATUS": 5.0,
    "OBSTACLE_DISTANCE": 10.0, "DISTANCE_SENSOR": 10.0,  # a companion's avoidance reads them at the sensor's rate
}
NORMAL_RATES = {
    "HEARTBEAT": 1.0, "SYS_STATUS": 1.0, "EXTENDED_SYS_STATE": 1.0, "ATTITUDE": 15.0,
    "ATTITUDE_QUATERNION": 10.0, "GLOBAL_POSITION_INT": 5.0, "LOCAL_POSITION_NED": 1.0, "ALTITUDE": 1.0,
    "VFR_HUD": 4.0, "GPS_RAW_INT": 1.0, "SYSTEM_TIME": 1.0, "HOME_POSITION": 0.5, "BATTERY_STATUS": 0.5,
    "SERVO_OUTPUT_RAW": 1.0, "MISSION_CURRENT": 1.0, "POSITION_TARGET_LOCAL_NED": 1.0, "ATTITUDE_TARGET": 2.0,
    "FENCE_STATUS": 1.0, "ORBIT_EXECUTION_STATUS": 2.0, "OBSTACLE_DISTANCE": 1.0, "DISTANCE_SENSOR": 0.5,
}
# Every other stream module (e.g. ACTUATOR_OUTPUT_STATUS) is off by default and can be
# switched on per link with SET_MESSAGE_INTERVAL or sent once with REQUEST_MESSAGE.

# Bytes on the wire per frame of each stream (MAVLink 2: 10 header + payload + 2 CRC; a
# signature adds SIGNATURE_BYTES). An upper bound: MAVLink 2 trims trailing zeros. Used
# for PX4's bandwidth estimate in the per-link rate control (vehicle.py).
FRAME_BYTES = {name: mavlink.mavlink_map[i].unpacker.size + 12 for name, i in MSG_IDS.items()}
SIGNATURE_BYTES = 13
# Streams whose rate the link's rate control never lowers (PX4's const_rate streams).
CONST_RATE = frozenset({"HEARTBEAT"})
