"""MAVLink telemetry -> the viewer's series: one decoder for a .tlog and for a live link.

It reads what any MAVLink autopilot (fcuemu, PX4) streams to a ground station, from the
autopilot component (compid 1) of one system: ATTITUDE_QUATERNION, LOCAL_POSITION_NED,
POSITION_TARGET_LOCAL_NED, ATTITUDE_TARGET, SERVO_OUTPUT_RAW, BATTERY_STATUS (or SYS_STATUS),
HEARTBEAT (armed), HOME_POSITION, GPS_GLOBAL_ORIGIN, STATUSTEXT; and the mission and fence
items of a mission-protocol transfer seen in either direction (an upload a client made, or a
download), kept once the transfer is acknowledged as accepted.

Time is the vehicle's: `time_boot_ms` / `time_usec` where a message carries it; a message
without one is placed at the latest vehicle time seen.
"""

from __future__ import annotations

import math
import threading

import numpy as np

from .flight import Flight, MissionItem, Region, Series, lla_to_ned

AUTOPILOT_COMPID = 1
MAV_MODE_FLAG_SAFETY_ARMED = 128
MISSION_ACCEPTED = 0
TYPE_MISSION, TYPE_FENCE = 0, 1
# NAV commands that fly to (or stay at) a place; their x/y/z are a position.
_PLACED = {16: "WP", 17: "LOITER", 18: "LOITER", 19: "LOITER", 21: "LAND", 22: "TAKEOFF", 31: "LOITER",
           82: "SPLINE", 84: "VTOL TAKEOFF", 85: "VTOL LAND"}
_RTL = 20
_FENCE_POLY = {5001: "fence-inclusion", 5002: "fence-exclusion"}
_FENCE_CIRCLE = {5003: "fence-inclusion", 5004: "fence-exclusion"}
_GLOBAL_REL = {3, 6, 11}  # relative altitude frames (11: terrain, shown relative)
_GLOBAL_AMSL = {0, 5}
_LOCAL_NED = {1, 7}  # MAV_FRAME_LOCAL_NED; MISSION_ITEM_INT local x/y are m * 1e4
MAX_ROWS = 400_000  # per series on a live link; the oldest half goes when full


class TelemetryDecoder:
    """Feed it messages (`handle`); read a `Flight` (`flight()`) or the latest values (`latest`)."""

    def __init__(self, sysid: int | None = None, bounded: bool = False):
        self.sysid = sysid  # None: adopt the first autopilot heard
        self.bounded = bounded
        self.now_s = 0.0
        self.rows: dict[str, list] = {}
        self.home_lla = None
        self.home_ned_m = None
        self.origin_lla = None
        self.items = {TYPE_MISSION: [], TYPE_FENCE: []}  # accepted (seq, frame, command, p1, x, y, z)
        self._pending: dict[int, dict] = {}
        self.messages: list = []
        self.version = 0  # counts changes to home / mission / fence
        self.lock = threading.Lock()

    # -- input --------------------------------------------------------------------------------
    def handle(self, msg) -> None:
        mtype = msg.get_type()
        if mtype.startswith("MISSION_"):
            self._mission(msg, mtype)
            return
        if msg.get_srcComponent() != AUTOPILOT_COMPID:
            return
        if self.sysid is None:  # the first autopilot heard (a heartbeat, or telemetry in a log cut short)
            if mtype not in _HANDLERS or (mtype == "HEARTBEAT" and msg.autopilot == 8):  # 8: not an autopilot
                return
            self.sysid = msg.get_srcSystem()
        if msg.get_srcSystem() != self.sysid:
            return
        handler = _HANDLERS.get(mtype)
        if handler is not None:
            with self.lock:
                handler(self, msg)

    def _t_ms(self, ms) -> float:
        self.now_s = ms / 1000.0
        return self.now_s

    def _t_us(self, us) -> float:
        if us:
            self.now_s = us / 1e6
        return self.now_s

    def add(self, name: str, t_s: float, value) -> None:
        rows = self.rows.setdefault(name, [])
        rows.append((t_s, value))
        if self.bounded and len(rows) > MAX_ROWS:
            del rows[: MAX_ROWS // 2]

    def _mission(self, msg, mtype: str) -> None:
        mt = getattr(msg, "mission_type", TYPE_MISSION)
        if mt not in self.items:
            return
        with self.lock:
            if mtype == "MISSION_COUNT":
                self._pending[mt] = {"count": msg.count, "items": {}}
            elif mtype in ("MISSION_ITEM_INT", "MISSION_ITEM") and mt in self._pending:
                scale = 1e7 if mtype == "MISSION_ITEM_INT" else 1.0
                x, y = msg.x / scale, msg.y / scale
                if msg.frame in _LOCAL_NED and mtype == "MISSION_ITEM_INT":
                    x, y = msg.x / 1e4, msg.y / 1e4
                self._pending[mt]["items"][msg.seq] = (msg.seq, msg.frame, msg.command, msg.param1, x, y, msg.z)
            elif mtype == "MISSION_ACK" and msg.type == MISSION_ACCEPTED:
                p = self._pending.pop(mt, None)
                if p is not None and len(p["items"]) == p["count"]:
                    self.items[mt] = [p["items"][i] for i in sorted(p["items"])]
                    self.version += 1
            elif mtype == "MISSION_CLEAR_ALL":
                self._pending[mt] = {"count": 0, "items": {}}

    # -- output -------------------------------------------------------------------------------
    def latest(self, name: str):
        rows = self.rows.get(name)
        return rows[-1] if rows else None

    def series(self, name: str) -> Series | None:
        rows = self.rows.get(name)
        if not rows:
            return None
        t = np.array([r[0] for r in rows], dtype=float)
        v = np.array([r[1] for r in rows], dtype=float)
        return Series(t, v)

    def reference(self):
        """(lla, ned) of a point known in both frames: the local origin, else home."""
        if self.origin_lla is not None:
            return self.origin_lla, (0.0, 0.0, 0.0)
        if self.home_lla is not None:
            return self.home_lla, self.home_ned_m
        return None, None

    def mission_items(self) -> list:
        ref, ref_ned = self.reference()
        out = []
        for seq, frame, cmd, _p1, x, y, z in self.items[TYPE_MISSION]:
            ned = None
            if cmd in _PLACED:
                ned = _item_ned(frame, x, y, z, ref, ref_ned, self.home_ned_m)
            elif cmd == _RTL and self.home_ned_m is not None:
                ned = tuple(self.home_ned_m)
            if ned is not None or cmd == _RTL:
                out.append(MissionItem(seq, cmd, ned, f"{seq} {_PLACED.get(cmd, 'RTL')}"))
        return out

    def regions(self) -> list:
        ref, ref_ned = self.reference()
        if ref is None:
            return []
        out, poly, kind, need = [], [], None, 0
        for _seq, frame, cmd, p1, x, y, z in self.items[TYPE_FENCE]:
            if cmd in _FENCE_POLY:
                n, e, _ = lla_to_ned(x, y, ref[2], ref, ref_ned)
                if not poly:
                    kind, need = _FENCE_POLY[cmd], int(p1)
                poly.append((n, e))
                if len(poly) >= need:
                    out.append(Region(kind, polygon_ne_m=np.array(poly)))
                    poly = []
            elif cmd in _FENCE_CIRCLE:
                n, e, _ = lla_to_ned(x, y, ref[2], ref, ref_ned)
                out.append(Region(_FENCE_CIRCLE[cmd], center_ne_m=(n, e), radius_m=float(p1)))
        return out

    def flight(self, source: str = "") -> Flight:
        with self.lock:
            f = Flight(source=source, home_ned_m=self.home_ned_m, home_lla=self.home_lla,
                       mission=self.mission_items(), regions=self.regions(), messages=list(self.messages))
            for name in self.rows:
                if name in ("sys_battery_v", "sys_battery_pct"):
                    continue
                s = self.series(name)
                if s is not None:
                    f.series[name] = s
            for name in ("battery_v", "battery_pct"):  # SYS_STATUS where no BATTERY_STATUS came
                if name not in f.series and self.rows.get("sys_" + name):
                    f.series[name] = self.series("sys_" + name)
        return f


def _item_ned(frame, x, y, z, ref, ref_ned, home_ned):
    if frame in _LOCAL_NED:
        return (x, y, z)
    if ref is None:
        return None
    if x == 0 and y == 0:  # "here": a takeoff or land where the vehicle is; shown above home
        if home_ned is None:
            return None
        return (home_ned[0], home_ned[1], home_ned[2] - z)
    if frame in _GLOBAL_REL:
        home_alt = ref[2] if home_ned is None else ref[2] - (home_ned[2] - ref_ned[2])
        return lla_to_ned(x, y, home_alt + z, ref, ref_ned)
    if frame in _GLOBAL_AMSL:
        return lla_to_ned(x, y, z, ref, ref_ned)
    return None


def _nan_if(masked: bool, values) -> tuple:
    return tuple(math.nan for _ in values) if masked else tuple(values)


def _attitude_quaternion(d: TelemetryDecoder, m) -> None:
    t = d._t_ms(m.time_boot_ms)
    d.add("q_wxyz", t, (m.q1, m.q2, m.q3, m.q4))
    d.add("rates_frd_rad_s", t, (m.rollspeed, m.pitchspeed, m.yawspeed))


def _local_position(d: TelemetryDecoder, m) -> None:
    t = d._t_ms(m.time_boot_ms)
    d.add("pos_ned_m", t, (m.x, m.y, m.z))
    d.add("vel_ned_m_s", t, (m.vx, m.vy, m.vz))


def _position_target(d: TelemetryDecoder, m) -> None:
    t = d._t_ms(m.time_boot_ms)
    d.add("pos_sp_ned_m", t, _nan_if(bool(m.type_mask & 0b111), (m.x, m.y, m.z)))


def _attitude_target(d: TelemetryDecoder, m) -> None:
    t = d._t_ms(m.time_boot_ms)
    d.add("q_sp_wxyz", t, _nan_if(bool(m.type_mask & 128), m.q))
    d.add("rates_sp_frd_rad_s", t, _nan_if(bool(m.type_mask & 0b111), (m.body_roll_rate, m.body_pitch_rate,
                                                                         m.body_yaw_rate)))


def _servo_output(d: TelemetryDecoder, m) -> None:
    t = d._t_us(m.time_usec)
    pwm = (m.servo1_raw, m.servo2_raw, m.servo3_raw, m.servo4_raw)
    d.add("rotor_cmd", t, tuple(min(1.0, max(0.0, (p - 1000) / 1000.0)) for p in pwm))


def _battery_status(d: TelemetryDecoder, m) -> None:
    if m.id != 0:
        return
    mv = m.voltages[0]
    d.add("battery_v", d.now_s, mv / 1000.0 if mv != 65535 else math.nan)
    d.add("battery_pct", d.now_s, m.battery_remaining if m.battery_remaining >= 0 else math.nan)


def _sys_status(d: TelemetryDecoder, m) -> None:
    if m.voltage_battery != 65535:
        d.add("sys_battery_v", d.now_s, m.voltage_battery / 1000.0)
    if m.battery_remaining >= 0:
        d.add("sys_battery_pct", d.now_s, m.battery_remaining)


def _heartbeat(d: TelemetryDecoder, m) -> None:
    d.add("armed", d.now_s, 1.0 if m.base_mode & MAV_MODE_FLAG_SAFETY_ARMED else 0.0)


def _home(d: TelemetryDecoder, m) -> None:
    lla = (m.latitude * 1e-7, m.longitude * 1e-7, m.altitude * 1e-3)
    ned = (m.x, m.y, m.z)
    if lla != d.home_lla or ned != d.home_ned_m:
        d.home_lla, d.home_ned_m = lla, ned
        d.version += 1


def _origin(d: TelemetryDecoder, m) -> None:
    lla = (m.latitude * 1e-7, m.longitude * 1e-7, m.altitude * 1e-3)
    if lla != d.origin_lla:
        d.origin_lla = lla
        d.version += 1


def _statustext(d: TelemetryDecoder, m) -> None:
    d.messages.append((d.now_s, m.severity, m.text))


_HANDLERS = {
    "ATTITUDE_QUATERNION": _attitude_quaternion, "LOCAL_POSITION_NED": _local_position,
    "POSITION_TARGET_LOCAL_NED": _position_target, "ATTITUDE_TARGET": _attitude_target,
    "SERVO_OUTPUT_RAW": _servo_output, "BATTERY_STATUS": _battery_status, "SYS_STATUS": _sys_status,
    "HEARTBEAT": _heartbeat, "HOME_POSITION": _home, "GPS_GLOBAL_ORIGIN": _origin, "STATUSTEXT": _statustext,
}
