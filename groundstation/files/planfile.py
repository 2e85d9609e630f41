"""Mission files: QGroundControl `.plan` (JSON) and `QGC WPL 110` (text), read and written. Pure.

A mission is a list of MissionItem (MAVLink mission item semantics: command, frame,
param1..4, x/y/z = param5..7 with x/y in degrees for global frames) plus the planned
home position. The vehicle's list starts at seq 0 (PX4 has no home item).

`.plan`: QGroundControl's JSON plan (fileType "Plan", mission.version 2). SimpleItems
map one to one; complex items (survey, corridor scan) are flattened through the
SimpleItems QGroundControl stores in them. DO_JUMP's param1 is a doJumpId in a .plan
file and a sequence number on the vehicle; we translate both ways. NaN parameters
are `null` in JSON.

`QGC WPL 110`: one tab-separated line per item, ``INDEX CURRENT FRAME COMMAND P1 P2 P3
P4 X Y Z AUTOCONTINUE``. Line 0 is the planned home position (as QGroundControl and
MAVProxy write it), so items 1..N are the vehicle's items 0..N-1.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field, replace

from pymavlink.dialects.v20 import common as mavlink

from fcuemu.iolib.files import atomic_write

NAN = float("nan")

# MAV_FRAME classes: how x/y travel in MISSION_ITEM_INT.
GLOBAL_FRAMES = {0, 3, 5, 6, 10, 11}  # x/y = lat/lon degrees (degE7 on the wire)
LOCAL_FRAMES = {1, 4, 7, 8, 9, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21}  # x/y = metres (x 1e4 on the wire)
FRAME_MISSION = 2  # x/y are plain parameters (sent as integers)
RELATIVE_FRAMES = {3, 6}
TERRAIN_FRAMES = {10, 11}

CMD_NAV_WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT
CMD_NAV_LOITER_UNLIM = mavlink.MAV_CMD_NAV_LOITER_UNLIM
CMD_NAV_LOITER_TURNS = mavlink.MAV_CMD_NAV_LOITER_TURNS
CMD_NAV_LOITER_TIME = mavlink.MAV_CMD_NAV_LOITER_TIME
CMD_NAV_RETURN_TO_LAUNCH = mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
CMD_NAV_LAND = mavlink.MAV_CMD_NAV_LAND
CMD_NAV_TAKEOFF = mavlink.MAV_CMD_NAV_TAKEOFF
CMD_DO_JUMP = mavlink.MAV_CMD_DO_JUMP
CMD_DO_CHANGE_SPEED = mavlink.MAV_CMD_DO_CHANGE_SPEED
NAV_WITH_POSITION = {CMD_NAV_WAYPOINT, CMD_NAV_LOITER_UNLIM, CMD_NAV_LOITER_TURNS, CMD_NAV_LOITER_TIME,
                     CMD_NAV_LAND, CMD_NAV_TAKEOFF}

# The short names missions are shown with (MAV_CMD_ without it, and NAV_ dropped); others are CMD_<number>.
COMMAND_NAMES = {
    CMD_NAV_WAYPOINT: "WAYPOINT", CMD_NAV_LOITER_UNLIM: "LOITER_UNLIM", CMD_NAV_LOITER_TURNS: "LOITER_TURNS",
    CMD_NAV_LOITER_TIME: "LOITER_TIME", CMD_NAV_RETURN_TO_LAUNCH: "RETURN_TO_LAUNCH", CMD_NAV_LAND: "LAND",
    CMD_NAV_TAKEOFF: "TAKEOFF", CMD_DO_JUMP: "DO_JUMP", CMD_DO_CHANGE_SPEED: "DO_CHANGE_SPEED",
    mavlink.MAV_CMD_DO_SET_SERVO: "DO_SET_SERVO", mavlink.MAV_CMD_DO_SET_ROI: "DO_SET_ROI",
    mavlink.MAV_CMD_DO_SET_CAM_TRIGG_DIST: "DO_SET_CAM_TRIGG_DIST",
    mavlink.MAV_CMD_IMAGE_START_CAPTURE: "IMAGE_START_CAPTURE", mavlink.MAV_CMD_NAV_DELAY: "DELAY",
    mavlink.MAV_CMD_CONDITION_DELAY: "CONDITION_DELAY", mavlink.MAV_CMD_CONDITION_YAW: "CONDITION_YAW",
    mavlink.MAV_CMD_DO_SET_ROI_LOCATION: "DO_SET_ROI_LOCATION", mavlink.MAV_CMD_DO_SET_ROI_NONE: "DO_SET_ROI_NONE",
    mavlink.MAV_CMD_SET_CAMERA_MODE: "SET_CAMERA_MODE", mavlink.MAV_CMD_DO_LAND_START: "DO_LAND_START",
}

WPL_HEADER = "QGC WPL 110"


class PlanError(ValueError):
    """A mission file we cannot read (the message names the file and what is wrong)."""


@dataclass(frozen=True)
class MissionItem:
    command: int
    frame: int = 3
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: float = 0.0  # param5: latitude deg (global frames)
    y: float = 0.0  # param6: longitude deg
    z: float = 0.0  # param7: altitude m
    autocontinue: bool = True
    current: bool = False

    @property
    def params(self) -> tuple:
        return (self.param1, self.param2, self.param3, self.param4, self.x, self.y, self.z)

    @property
    def name(self) -> str:
        return COMMAND_NAMES.get(self.command, f"CMD_{self.command}")

    # -- MISSION_ITEM_INT -------------------------------------------------------
    def wire_xy(self) -> tuple[int, int]:
        """x and y as MISSION_ITEM_INT carries them for this frame."""
        if self.frame in GLOBAL_FRAMES:
            scale = 1e7
        elif self.frame in LOCAL_FRAMES:
            scale = 1e4
        else:
            scale = 1.0
        return _to_int(self.x, scale), _to_int(self.y, scale)

    @classmethod
    def from_wire(cls, frame: int, command: int, p1, p2, p3, p4, x: int, y: int, z: float,
                  autocontinue=1, current=0, is_int: bool = True) -> "MissionItem":
        if is_int:
            if frame in GLOBAL_FRAMES:
                fx, fy = x / 1e7, y / 1e7
            elif frame in LOCAL_FRAMES:
                fx, fy = x / 1e4, y / 1e4
            else:
                fx, fy = float(x), float(y)
        else:
            fx, fy = float(x), float(y)
        return cls(int(command), int(frame), float(p1), float(p2), float(p3), float(p4), fx, fy, float(z),
                   bool(autocontinue), bool(current))

    def same_as(self, other: "MissionItem", pos_tol_deg: float = 2e-7, tol: float = 1e-4) -> bool:
        """Equal after a trip over the wire (degE7 rounding, float32 parameters, NaN == NaN;
        a NaN x/y travels as integer 0)."""
        mine = (self.command, self.frame, bool(self.autocontinue))
        if mine != (other.command, other.frame, bool(other.autocontinue)):
            return False
        for i, (a, b) in enumerate(zip(self.params, other.params)):
            if a != a or b != b:
                if (a != a and b != b) or (i in (4, 5) and (a == 0 or b == 0)):
                    continue
                return False
            t = pos_tol_deg if (i in (4, 5) and self.frame in GLOBAL_FRAMES) else tol * max(1.0, abs(a))
            if abs(a - b) > t:
                return False
        return True


def _to_int(v: float, scale: float) -> int:
    if v != v or math.isinf(v):
        return 0
    return int(round(v * scale))


@dataclass
class Mission:
    items: list = field(default_factory=list)
    home: tuple | None = None  # planned home (lat deg, lon deg, alt AMSL m)
    cruise_speed: float = 15.0
    hover_speed: float = 5.0
    vehicle_type: int = 2  # MAV_TYPE_QUADROTOR
    firmware_type: int = 12  # MAV_AUTOPILOT_PX4

    def __len__(self) -> int:
        return len(self.items)

    def same_items(self, other: "Mission") -> bool:
        return len(self.items) == len(other.items) and all(a.same_as(b) for a, b in zip(self.items, other.items))


# -- format detection ----------------------------------------------------------------
def detect_format(path: str, text: str | None = None) -> str:
    """'plan' or 'wpl', from the content if given, else the extension."""
    if text is not None:
        s = text.lstrip()
        if s.startswith("{"):
            return "plan"
        if s.startswith("QGC WPL"):
            return "wpl"
        raise PlanError(f"{path}: neither a QGroundControl .plan (JSON) nor a 'QGC WPL 110' file")
    ext = os.path.splitext(path)[1].lower()
    if ext == ".plan":
        return "plan"
    if ext in (".waypoints", ".wpl", ".txt", ".mission"):
        return "wpl"
    raise PlanError(f"{path}: cannot tell the format from the name; use .plan or .waypoints")


def load(path: str) -> Mission:
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise PlanError(f"cannot read {path}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise PlanError(f"{path}: not a text file (a mission is a QGC .plan or QGC WPL 110 file)") from None
    return parse(text, path)


def parse(text: str, path: str = "<mission>") -> Mission:
    fmt = detect_format(path, text)
    return parse_plan(text, path) if fmt == "plan" else parse_wpl(text, path)


def save(mission: Mission, path: str, fmt: str | None = None) -> None:
    fmt = fmt or detect_format(path)
    text = write_plan(mission) if fmt == "plan" else write_wpl(mission)
    atomic_write(path, text)


# -- .plan ------------------------------------------------------------------------
def _num(v, where: str) -> float:
    if v is None:
        return NAN
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise PlanError(f"{where}: expected a number or null, got {v!r}")
    return float(v)


def _simple_item(obj: dict, where: str) -> tuple[MissionItem, int | None]:
    for key in ("command", "params"):
        if key not in obj:
            raise PlanError(f"{where}: SimpleItem without {key!r}")
    params = obj["params"]
    if not isinstance(params, list) or len(params) != 7:
        raise PlanError(f"{where}: 'params' must be a list of 7 numbers")
    p = [_num(v, f"{where} params[{i}]") for i, v in enumerate(params)]
    command = obj["command"]
    if not isinstance(command, int) or isinstance(command, bool):
        raise PlanError(f"{where}: 'command' must be an integer")
    frame = obj.get("frame", 3)
    if not isinstance(frame, int) or isinstance(frame, bool):
        raise PlanError(f"{where}: 'frame' must be an integer")
    item = MissionItem(command, frame, p[0], p[1], p[2], p[3], p[4], p[5], p[6],
                       bool(obj.get("autoContinue", True)))
    jump_id = obj.get("doJumpId")
    return item, jump_id if isinstance(jump_id, int) else None


def parse_plan(text: str, path: str = "<plan>") -> Mission:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise PlanError(f"{path}: not valid JSON ({e.msg} at line {e.lineno})") from None
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise PlanError(f"{path}: not a QGroundControl plan (fileType is not 'Plan')")
    mission = doc.get("mission")
    if not isinstance(mission, dict):
        raise PlanError(f"{path}: no 'mission' object")
    raw_items = mission.get("items", [])
    if not isinstance(raw_items, list):
        raise PlanError(f"{path}: mission.items is not a list")
    items: list[MissionItem] = []
    jump_ids: list[int | None] = []
    for i, obj in enumerate(raw_items):
        where = f"{path}: mission item {i}"
        if not isinstance(obj, dict):
            raise PlanError(f"{where}: not an object")
        kind = obj.get("type", "SimpleItem")
        if kind == "SimpleItem":
            it, jid = _simple_item(obj, where)
            items.append(it)
            jump_ids.append(jid)
        elif kind == "ComplexItem":
            sub = (obj.get("TransectStyleComplexItem") or {}).get("Items")
            if not isinstance(sub, list):
                raise PlanError(f"{where}: complex item {obj.get('complexItemType', '?')!r} without generated "
                                "items (re-save it with QGroundControl)")
            for k, s in enumerate(sub):
                it, jid = _simple_item(s, f"{where} sub-item {k}")
                items.append(it)
                jump_ids.append(jid)
        else:
            raise PlanError(f"{where}: unknown item type {kind!r}")
    # DO_JUMP: doJumpId -> vehicle sequence number.
    seq_of = {jid: k for k, jid in enumerate(jump_ids) if jid is not None}
    for k, it in enumerate(items):
        if it.command == CMD_DO_JUMP:
            jid = int(it.param1) if it.param1 == it.param1 else -1
            if jid not in seq_of:
                raise PlanError(f"{path}: DO_JUMP at item {k} targets doJumpId {jid}, which no item has")
            items[k] = replace(it, param1=float(seq_of[jid]))
    home = mission.get("plannedHomePosition")
    home_t = None
    if isinstance(home, list) and len(home) >= 2 and all(isinstance(v, (int, float)) for v in home[:3]):
        home_t = (float(home[0]), float(home[1]), float(home[2]) if len(home) > 2 else 0.0)
    return Mission(items, home_t, float(mission.get("cruiseSpeed", 15.0) or 15.0),
                   float(mission.get("hoverSpeed", 5.0) or 5.0), int(mission.get("vehicleType", 2) or 2),
                   int(mission.get("firmwareType", 12) or 12))


def _json_num(v: float):
    if v != v or math.isinf(v):
        return None
    if float(v).is_integer() and abs(v) < 1e15:
        return int(v)
    return v


_ALT_MODE = {3: 1, 6: 1, 0: 2, 5: 2, 10: 4, 11: 4}  # frame -> QGroundControl AltitudeMode


def write_plan(mission: Mission) -> str:
    out_items = []
    for k, it in enumerate(mission.items):
        p = list(it.params)
        if it.command == CMD_DO_JUMP and p[0] == p[0]:
            p[0] = float(int(p[0]) + 1)  # seq -> doJumpId
        obj = {"autoContinue": bool(it.autocontinue), "command": it.command, "doJumpId": k + 1,
               "frame": it.frame, "params": [_json_num(v) for v in p], "type": "SimpleItem"}
        if it.command in NAV_WITH_POSITION and it.frame in GLOBAL_FRAMES:
            obj["Altitude"] = _json_num(it.z)
            obj["AltitudeMode"] = _ALT_MODE.get(it.frame, 1)
            obj["AMSLAltAboveTerrain"] = None
        out_items.append(obj)
    home = mission.home or _guess_home(mission)
    doc = {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": _json_num(mission.cruise_speed),
            "firmwareType": mission.firmware_type,
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": _json_num(mission.hover_speed),
            "items": out_items,
            "plannedHomePosition": [home[0], home[1], home[2]],
            "vehicleType": mission.vehicle_type,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
    return json.dumps(doc, indent=4, allow_nan=False) + "\n"


def _guess_home(mission: Mission) -> tuple:
    for it in mission.items:
        if it.frame in GLOBAL_FRAMES and (it.x or it.y):
            return (it.x, it.y, 0.0)
    return (0.0, 0.0, 0.0)


# -- QGC WPL 110 ------------------------------------------------------------------------
def _wpl_float(tok: str, where: str) -> float:
    try:
        return float(tok)
    except ValueError:
        raise PlanError(f"{where}: {tok!r} is not a number") from None


def _wpl_int(tok: str, where: str) -> int:
    try:
        f = float(tok)
    except ValueError:
        raise PlanError(f"{where}: {tok!r} is not an integer") from None
    if f != int(f):
        raise PlanError(f"{where}: {tok!r} is not an integer")
    return int(f)


def parse_wpl(text: str, path: str = "<wpl>") -> Mission:
    lines = text.splitlines()
    if not lines or lines[0].strip() != WPL_HEADER:
        got = lines[0].strip() if lines else ""
        if got.startswith("QGC WPL"):
            raise PlanError(f"{path}: {got!r} is not supported (only {WPL_HEADER!r})")
        raise PlanError(f"{path}: first line must be {WPL_HEADER!r}")
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        tok = s.split()
        where = f"{path}:{n}"
        if len(tok) != 12:
            raise PlanError(f"{where}: expected 12 fields (INDEX CURRENT FRAME COMMAND P1..P4 X Y Z AUTOCONTINUE), "
                            f"got {len(tok)}")
        idx = _wpl_int(tok[0], where)
        cur = _wpl_int(tok[1], where)
        frame = _wpl_int(tok[2], where)
        cmd = _wpl_int(tok[3], where)
        p = [_wpl_float(t, where) for t in tok[4:11]]
        ac = _wpl_int(tok[11], where)
        if idx != len(rows):
            raise PlanError(f"{where}: index {idx}, expected {len(rows)}")
        rows.append(MissionItem(cmd, frame, p[0], p[1], p[2], p[3], p[4], p[5], p[6], bool(ac), bool(cur)))
    if not rows:
        return Mission([], None)
    home_row = rows[0]
    home = (home_row.x, home_row.y, home_row.z)
    items = [replace(r, current=False) for r in rows[1:]]
    # DO_JUMP targets count file lines (home is 0): vehicle seq = line index - 1.
    items = [replace(it, param1=it.param1 - 1) if it.command == CMD_DO_JUMP and it.param1 >= 1 else it
             for it in items]
    return Mission(items, home)


def _fmt(v: float) -> str:
    if v != v:
        return "nan"
    if float(v).is_integer() and abs(v) < 1e15:
        return str(int(v))
    return repr(float(v))


def write_wpl(mission: Mission) -> str:
    home = mission.home or _guess_home(mission)
    lines = [WPL_HEADER,
             "\t".join(["0", "1", "0", "16", "0", "0", "0", "0", _fmt(home[0]), _fmt(home[1]), _fmt(home[2]), "1"])]
    for k, it in enumerate(mission.items, start=1):
        p = list(it.params)
        if it.command == CMD_DO_JUMP and p[0] == p[0]:
            p[0] = p[0] + 1
        lines.append("\t".join([str(k), "0", str(it.frame), str(it.command)] + [_fmt(v) for v in p]
                               + ["1" if it.autocontinue else "0"]))
    return "\n".join(lines) + "\n"
