"""The stored mission: MAVLink mission items (MISSION_ITEM_INT semantics) and the progress state.

Items are validated as a whole before they replace the stored mission, so a bad
upload leaves the old mission untouched.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

# MAV_CMD values we fly.
NAV_WAYPOINT = 16
NAV_LOITER_UNLIM = 17
NAV_LOITER_TIME = 19
NAV_RETURN_TO_LAUNCH = 20
NAV_LAND = 21
NAV_TAKEOFF = 22
NAV_DELAY = 93
DO_JUMP = 177
DO_CHANGE_SPEED = 178
# Payload items a PX4 mission may carry (camera, gimbal): accepted and stored so a plan
# round-trips, skipped in flight (this vehicle has no payload). MAVSDK adds them for
# MissionItem.camera_action / gimbal_*.
DO_SET_CAM_TRIGG_DIST = 206
DO_MOUNT_CONTROL = 205
DO_GIMBAL_MANAGER_PITCHYAW = 1000
DO_GIMBAL_MANAGER_CONFIGURE = 1001
IMAGE_START_CAPTURE = 2000
IMAGE_STOP_CAPTURE = 2001
VIDEO_START_CAPTURE = 2500
VIDEO_STOP_CAPTURE = 2501
PAYLOAD_COMMANDS = {DO_SET_CAM_TRIGG_DIST, DO_MOUNT_CONTROL, DO_GIMBAL_MANAGER_PITCHYAW, DO_GIMBAL_MANAGER_CONFIGURE,
                    IMAGE_START_CAPTURE, IMAGE_STOP_CAPTURE, VIDEO_START_CAPTURE, VIDEO_STOP_CAPTURE}
# Positional items: a global frame and a position (lat/lon 0,0 = "here").
NAV_COMMANDS = {NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME, NAV_LAND, NAV_TAKEOFF}
# Items done at once when reached in the sequence (no position).
IMMEDIATE_COMMANDS = {DO_CHANGE_SPEED} | PAYLOAD_COMMANDS
SUPPORTED = NAV_COMMANDS | {NAV_RETURN_TO_LAUNCH, NAV_DELAY, DO_JUMP} | IMMEDIATE_COMMANDS
# Speed types of DO_CHANGE_SPEED (param1): airspeed and ground speed set the cruise speed; a multicopter
# flies no separate climb / descent speed item.
SPEED_TYPES = (0, 1)
MAX_ITEMS = 2000  # PX4's dataman mission capacity (DM_KEY_WAYPOINTS_OFFBOARD)

# MAV_FRAME values.
FRAME_GLOBAL = 0
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_GLOBAL_TERRAIN_ALT = 10
FRAME_GLOBAL_TERRAIN_ALT_INT = 11
GLOBAL_FRAMES = {FRAME_GLOBAL, FRAME_GLOBAL_INT}  # altitude AMSL
RELATIVE_FRAMES = {FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT}  # altitude above home
# PX4 takes no terrain-relative mission items (MAV_MISSION_UNSUPPORTED_FRAME), nor local frames.

# MISSION_CURRENT.mission_state (MISSION_STATE enum).
STATE_UNKNOWN, STATE_NO_MISSION, STATE_NOT_STARTED, STATE_ACTIVE, STATE_PAUSED, STATE_COMPLETE = range(6)


@dataclass(frozen=True, slots=True)
class MissionItem:
    seq: int
    frame: int
    command: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int  # latitude degE7 (global frames)
    y: int  # longitude degE7
    z: float  # altitude m (AMSL or relative, by frame)
    autocontinue: int = 1

    @property
    def lat_deg(self) -> float:
        return self.x * 1e-7

    @property
    def lon_deg(self) -> float:
        return self.y * 1e-7


class MissionError(ValueError):
    """An item we cannot accept; `code` is the MAV_MISSION_RESULT to answer with."""

    def __init__(self, code: int, text: str):
        super().__init__(text)
        self.code = code


# MAV_MISSION_RESULT values used in validation.
MISSION_ERROR = 1
MISSION_UNSUPPORTED_FRAME = 2
MISSION_UNSUPPORTED = 3
MISSION_NO_SPACE = 4
MISSION_INVALID_PARAM1 = 6
MISSION_INVALID_PARAM2 = 7
MISSION_INVALID_PARAM4 = 9
MISSION_INVALID_PARAM5_X = 10
MISSION_INVALID_PARAM6_Y = 11
MISSION_INVALID_PARAM7 = 12
MISSION_INVALID_SEQUENCE = 13


def validate(item: MissionItem) -> None:
    """Raise MissionError for an item this firmware cannot fly."""
    if item.command not in SUPPORTED:
        raise MissionError(MISSION_UNSUPPORTED, f"item {item.seq}: command {item.command} not supported")
    if item.command in NAV_COMMANDS:
        if item.frame not in GLOBAL_FRAMES | RELATIVE_FRAMES:
            raise MissionError(MISSION_UNSUPPORTED_FRAME, f"item {item.seq}: frame {item.frame} not supported")
        if not (-900000000 <= item.x <= 900000000):
            raise MissionError(MISSION_INVALID_PARAM5_X, f"item {item.seq}: latitude {item.x * 1e-7} out of range")
        if not (-1800000000 <= item.y <= 1800000000):
            raise MissionError(MISSION_INVALID_PARAM6_Y, f"item {item.seq}: longitude {item.y * 1e-7} out of range")
        if not math.isfinite(item.z):
            raise MissionError(MISSION_INVALID_PARAM7, f"item {item.seq}: altitude is not a number")
    if item.command in (NAV_WAYPOINT, NAV_LOITER_TIME):
        if math.isfinite(item.param1) and item.param1 < 0:
            raise MissionError(MISSION_INVALID_PARAM1, f"item {item.seq}: negative hold time")
        if item.command == NAV_WAYPOINT and math.isfinite(item.param2) and item.param2 < 0:
            raise MissionError(MISSION_INVALID_PARAM2, f"item {item.seq}: negative acceptance radius")
    if item.command == DO_CHANGE_SPEED:
        if not (math.isfinite(item.param2) and item.param2 > 0 or item.param2 == -1):
            raise MissionError(MISSION_INVALID_PARAM2, f"item {item.seq}: speed {item.param2} invalid")
        if math.isfinite(item.param1) and int(item.param1) not in SPEED_TYPES:
            raise MissionError(MISSION_INVALID_PARAM1, f"item {item.seq}: speed type {item.param1:g} not supported "
                                                       "(0 airspeed, 1 ground speed)")
    if item.command == DO_JUMP:
        if not (math.isfinite(item.param1) and item.param1 == int(item.param1) and item.param1 >= 0):
            raise MissionError(MISSION_INVALID_PARAM1, f"item {item.seq}: jump target {item.param1} invalid")
        if not (math.isfinite(item.param2) and item.param2 == int(item.param2) and 0 <= item.param2 <= 65535):
            raise MissionError(MISSION_INVALID_PARAM2, f"item {item.seq}: jump repeat count {item.param2} invalid "
                                                       "(0..65535)")
    if item.command == NAV_DELAY and not (math.isfinite(item.param1) and item.param1 >= 0):
        # param1 = -1 selects a time of day (params 2-4): a vehicle clock we do not model.
        raise MissionError(MISSION_INVALID_PARAM1, f"item {item.seq}: NAV_DELAY needs a delay >= 0 s in param1")


class MissionStore:
    """The mission the vehicle flies, plus where it is in it.

    `check(items)` raises MissionError for a mission the vehicle must not fly (the firmware gives
    fcu/mission/feasibility.py's checks against its home); it runs on every replacement and again
    at mission start (`start_refusal`), when home may have changed.
    """

    def __init__(self, check=None):
        self.items: tuple[MissionItem, ...] = ()
        self.current = 0
        self.state = STATE_NO_MISSION
        self.version = 0  # bumped on every replacement (mission changed -> restart from 0)
        self.jumps = 0  # bumped by set_current (the executor goes to `current`)
        self.reached: list[int] = []  # seqs reached since last drained (MISSION_ITEM_REACHED)
        self.jump_counts: dict[int, int] = {}  # DO_JUMP seq -> jumps done (PX4's do_jump_current_count)
        self.check = check if check is not None else (lambda items: None)

    def replace(self, items) -> None:
        items = tuple(items)
        if len(items) > MAX_ITEMS:
            raise MissionError(MISSION_NO_SPACE, f"{len(items)} items, at most {MAX_ITEMS} fit")
        for i, it in enumerate(items):
            if it.seq != i:
                raise MissionError(MISSION_INVALID_SEQUENCE, f"item at position {i} has seq {it.seq}")
            validate(it)
            if it.command == DO_JUMP and (int(it.param1) >= len(items) or int(it.param1) == i):
                raise MissionError(MISSION_INVALID_PARAM1, f"item {i}: DO_JUMP to item {int(it.param1)}, the "
                                                           f"mission has items 0..{len(items) - 1}")
        if items:
            self.check(items)
        self.items = items
        self.current = 0
        self.state = STATE_NOT_STARTED if items else STATE_NO_MISSION
        self.jump_counts = {}
        self.version += 1

    def start_refusal(self, landed: bool) -> str | None:
        """Why the stored mission cannot start now (None: it can): the checks against the current home,
        and a mission whose next item lands while the vehicle is landed (PX4: "starts with landing")."""
        try:
            self.check(self.items)
        except MissionError as e:
            return str(e)
        if landed and self.items and self.items[0].command == NAV_LAND:
            return "Mission rejected: starts with landing"
        return None

    def clear(self) -> None:
        self.replace(())

    def set_current(self, seq: int) -> None:
        if not 0 <= seq < len(self.items):
            raise MissionError(MISSION_INVALID_SEQUENCE, f"seq {seq} outside mission of {len(self.items)} items")
        self.current = seq
        if self.state in (STATE_COMPLETE, STATE_NO_MISSION):
            self.state = STATE_NOT_STARTED
        self.jumps += 1
