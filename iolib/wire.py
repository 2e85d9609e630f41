"""The wire contract: every number the fcu, the sim, the ground station and the tools must agree on.

Each literal lives here and only here; the programs import it (as ArduPilot's SITL_Input or
PX4's simulator_mavlink fix the simulator interface for both of its ends). Two kinds:

- PX4's numbers, as PX4 defines them, so that clients written for PX4 SITL work unchanged: the
  UDP ports, the custom-mode numbers packed into HEARTBEAT.custom_mode, the simulator's
  component id, MAVLink 2 signing's epoch.
- fcuemu's own MAVLink additions, in the MAV_CMD_USER range (which no autopilot interprets):
  time control and disturbances (relayed by the fcu to the sim), snapshots (both processes),
  link control (the fcu's emulated radios), the fault ids those commands carry, and which
  MAV_CMD_INJECT_FAILURE pairs the sim models and which the fcu applies itself.
"""

from __future__ import annotations

# -- ports (PX4 SITL: simulator_mavlink, the mavlink module's onboard and GCS instances) --------
HIL_BASE_PORT = 4560    # the simulator link of instance N: UDP 4560 + N, bound by the sim
API_BASE_PORT = 14540   # the onboard (API) link of instance N: the vehicle sends to 14540 + N
GCS_PORT = 14550        # the ground-station link: every instance sends to 14550
MAX_INSTANCES = 256     # instances 0..255 (sysid 1 + N)

SIM_COMPID = 51         # the simulator's component id on the HIL link

# -- time control: COMMAND_LONG, relayed by the fcu from any client to the sim ------------------
SIM_CONTROL_CMD = 31010  # MAV_CMD_USER_1; param1 action, param2 periods (step), param3 speed factor
SIM_RUN, SIM_PAUSE, SIM_STEP = 0, 1, 2  # param1 of SIM_CONTROL_CMD
# The final COMMAND_ACK comes when the action is done; result_param2 = the vehicle time in ms.

# -- disturbances: COMMAND_LONG relayed to the sim ---------------------------------------------
SIM_DISTURB_CMD = 31011  # MAV_CMD_USER_2; param1 kind
DISTURB_WIND = 1         # param2..4 = wind N, E, D (m/s), param5 = gust standard deviation (m/s)
DISTURB_FAULT = 2        # param2 = a FAULT_IDS key, param3 = the fault's value
# Faults the sim applies, by the id COMMAND 31011 carries (param3: efficiency 0..1, or 1 = lost).
FAULT_IDS = {1: "motor1_efficiency", 2: "motor2_efficiency", 3: "motor3_efficiency", 4: "motor4_efficiency",
             10: "gps_lost", 11: "mag_lost", 12: "baro_lost"}
FAULTS = {name: fid for fid, name in FAULT_IDS.items()}

# Failure injection (MAV_CMD_INJECT_FAILURE, relayed by the fcu): param2 = FAILURE_UNIT, param3 =
# FAILURE_TYPE (MAVLink's numbers), param4 = instance (0 = all). The final COMMAND_ACK says whether the
# sim applied it (ACCEPTED), has no such instance (DENIED) or does not model the pair (UNSUPPORTED).
DISTURB_FAILURE = 3
DISTURB_POSE = 4         # param2..4 = roll, pitch, yaw (deg): hold the vehicle still in that attitude (a person
                         # turning it on the bench, e.g. for a calibration); param2 NaN = let go
# MAVLink's FAILURE_UNIT / FAILURE_TYPE numbers (common.xml), as the commands carry them.
FAILURE_UNITS = {"gyro": 0, "accel": 1, "mag": 2, "baro": 3, "gps": 4, "optical_flow": 5, "vio": 6,
                 "distance_sensor": 7, "airspeed": 8, "battery": 100, "motor": 101, "servo": 102,
                 "avoidance": 103, "rc_signal": 104, "mavlink_signal": 105}
FAILURE_TYPES = {"ok": 0, "off": 1, "stuck": 2, "garbage": 3, "wrong": 4, "slow": 5, "delayed": 6,
                 "intermittent": 7}
# The (unit, type) pairs the sim applies in its models (FAILURE_TYPE_OK clears any of them) ...
SIM_FAILURES = frozenset((FAILURE_UNITS[u], FAILURE_TYPES[t]) for u, t in (
    ("gyro", "off"), ("gyro", "stuck"), ("gyro", "garbage"),
    ("accel", "off"), ("accel", "stuck"), ("accel", "garbage"),
    ("mag", "off"), ("mag", "stuck"), ("mag", "garbage"),
    ("baro", "off"), ("baro", "stuck"), ("baro", "garbage"),
    ("gps", "off"),
    ("battery", "off"), ("battery", "wrong"),
    ("motor", "off"), ("motor", "stuck"), ("motor", "wrong")))
# ... and the pairs the fcu applies on its own links.
FCU_FAILURES = frozenset({(FAILURE_UNITS["rc_signal"], FAILURE_TYPES["off"]),
                          (FAILURE_UNITS["mavlink_signal"], FAILURE_TYPES["off"])})

SIM_COMMANDS = (SIM_CONTROL_CMD, SIM_DISTURB_CMD)  # what the fcu relays to the sim

# -- snapshots: COMMAND_LONG to the fcu, which has the sim do its part first -------------------------
SNAPSHOT_CMD = 31013  # MAV_CMD_USER_4; param1 action, param2 slot (a file in the vehicle's snapshot directory)
SNAPSHOT_SAVE, SNAPSHOT_LOAD, SNAPSHOT_RESET = 0, 1, 2  # param1 of SNAPSHOT_CMD (reset: the state at start)
# The final COMMAND_ACK comes when both processes are done; result_param2 = the vehicle time in ms.

# -- link control: COMMAND_LONG handled by the fcu (its emulated links) ------------------------
LINK_CONTROL_CMD = 31012  # MAV_CMD_USER_3; param1 action, param2 the link's index (api, gcs, extra0, ...)
LINK_UP, LINK_DOWN, LINK_SET, LINK_SET_RADIO = 0, 1, 2, 3  # param1 of LINK_CONTROL_CMD

# -- PX4 flight modes: HEARTBEAT.custom_mode = (main << 16) | (sub << 24) ----------------------
# name -> (main, sub), from PX4's px4_custom_mode.h. The first ten are the ones fcuemu flies.
PX4_MODES: dict[str, tuple[int, int]] = {
    "MANUAL": (1, 0),
    "ALTCTL": (2, 0),
    "POSCTL": (3, 0),
    "AUTO.TAKEOFF": (4, 2),
    "AUTO.LOITER": (4, 3),
    "AUTO.MISSION": (4, 4),
    "AUTO.RTL": (4, 5),
    "AUTO.LAND": (4, 6),
    "OFFBOARD": (6, 0),
    "STABILIZED": (7, 0),
    "ACRO": (5, 0),
    "AUTO.READY": (4, 1),
    "AUTO.FOLLOW_TARGET": (4, 8),
    "AUTO.PRECLAND": (4, 9),
    "POSCTL.ORBIT": (3, 1),
    "TERMINATION": (10, 0),
}
PX4_MAIN_AUTO = 4
PX4_MAIN_POSCTL = 3


def custom_mode(main: int, sub: int) -> int:
    """HEARTBEAT.custom_mode of a PX4 main/sub mode."""
    return (main << 16) | (sub << 24)


def split_custom_mode(custom: int) -> tuple[int, int]:
    """(main, sub) of a PX4 HEARTBEAT.custom_mode."""
    return (custom >> 16) & 0xFF, (custom >> 24) & 0xFF


# -- MAVLink 2 signing ----------------------------------------------------------------------------
SIGNING_EPOCH_S = 1420070400  # signing timestamps count 10 us since 2015-01-01 00:00 UTC
