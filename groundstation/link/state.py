"""What we know about one vehicle, folded from the messages it sends. Pure (no I/O, no clock).

`VehicleState.update(msg, now)` takes any pymavlink message (or anything with the
same attributes and `get_type()`); `snapshot()` gives a flat dict of plain values
(SI units, degrees for angles and coordinates) used by `status`, `watch`, `--json` and
the `gcs wait` conditions.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field

from ..protocols import modes

MAV_AUTOPILOT_NAMES = {0: "GENERIC", 3: "ARDUPILOTMEGA", 8: "INVALID", 12: "PX4"}
MAV_TYPE_NAMES = {0: "GENERIC", 1: "FIXED_WING", 2: "QUADROTOR", 3: "COAXIAL", 4: "HELICOPTER", 6: "GCS",
                  13: "HEXAROTOR", 14: "OCTOROTOR", 15: "TRICOPTER", 19: "VTOL_TAILSITTER_DUOROTOR",
                  20: "VTOL_TAILSITTER_QUADROTOR", 21: "VTOL_TILTROTOR"}
MAV_STATE_NAMES = {0: "UNINIT", 1: "BOOT", 2: "CALIBRATING", 3: "STANDBY", 4: "ACTIVE", 5: "CRITICAL",
                   6: "EMERGENCY", 7: "POWEROFF", 8: "FLIGHT_TERMINATION"}
LANDED_STATE_NAMES = {0: "UNDEFINED", 1: "ON_GROUND", 2: "IN_AIR", 3: "TAKEOFF", 4: "LANDING"}
MISSION_STATE_NAMES = {0: "UNKNOWN", 1: "NO_MISSION", 2: "NOT_STARTED", 3: "ACTIVE", 4: "PAUSED", 5: "COMPLETE"}
GPS_FIX_NAMES = {0: "NO_GPS", 1: "NO_FIX", 2: "2D", 3: "3D", 4: "DGPS", 5: "RTK_FLOAT", 6: "RTK_FIXED", 7: "STATIC",
                 8: "PPP"}
SEVERITY_NAMES = {0: "EMERGENCY", 1: "ALERT", 2: "CRITICAL", 3: "ERROR", 4: "WARNING", 5: "NOTICE", 6: "INFO",
                  7: "DEBUG"}

SENSOR_GYRO, SENSOR_ACCEL, SENSOR_MAG, SENSOR_BARO, SENSOR_GPS = 0x1, 0x2, 0x4, 0x8, 0x20
PREARM_CHECK = 0x10000000
EARTH_RADIUS_M = 6371000.0


def distance_m(lat1, lon1, lat2, lon2) -> float:
    """Great-circle distance (haversine), metres."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp, dl = p2 - p1, math.radians(lon2 - lon1)
    a = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * EARTH_RADIUS_M * math.asin(min(1.0, math.sqrt(a)))


def offset_latlon(lat, lon, north_m, east_m) -> tuple[float, float]:
    """The point `north_m`, `east_m` from (lat, lon), on a local tangent plane."""
    dlat = math.degrees(north_m / EARTH_RADIUS_M)
    dlon = math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(lat))))
    return lat + dlat, lon + dlon


@dataclass
class StatusText:
    t: float
    severity: int
    text: str

    @property
    def severity_name(self) -> str:
        return SEVERITY_NAMES.get(self.severity, str(self.severity))


def _text(raw) -> str:
    if isinstance(raw, (bytes, bytearray)):
        raw = raw.decode("utf-8", "replace")
    return raw.split("\x00", 1)[0]


@dataclass
class VehicleState:
    sysid: int
    compid: int = 1
    heartbeat: object = None
    last_heartbeat_t: float | None = None
    first_seen_t: float | None = None
    last_msg_t: float | None = None
    msgs: dict = field(default_factory=dict)  # type -> last message
    texts: collections.deque = field(default_factory=lambda: collections.deque(maxlen=50))
    text_count: int = 0
    reached: list = field(default_factory=list)  # MISSION_ITEM_REACHED seqs
    _chunks: dict = field(default_factory=dict)  # STATUSTEXT id -> [severity, parts, t]

    # -- folding messages -----------------------------------------------------------
    def update(self, msg, now: float) -> StatusText | None:
        """Fold one message in; returns a completed STATUSTEXT, if this message completed one."""
        t = msg.get_type()
        if self.first_seen_t is None:
            self.first_seen_t = now
        self.last_msg_t = now
        self.msgs[t] = msg
        if t == "HEARTBEAT":
            self.heartbeat = msg
            self.last_heartbeat_t = now
        elif t == "STATUSTEXT":
            return self._statustext(msg, now)
        elif t == "MISSION_ITEM_REACHED":
            self.reached.append(msg.seq)
            del self.reached[:-100]
        return None

    def _statustext(self, msg, now: float) -> StatusText | None:
        text = _text(msg.text)
        chunk_id = getattr(msg, "id", 0) or 0
        if chunk_id == 0:
            return self._add_text(now, msg.severity, text)
        entry = self._chunks.setdefault(chunk_id, [msg.severity, {}, now])
        entry[1][getattr(msg, "chunk_seq", 0)] = text
        if len(text) < 50:  # the last chunk is the short one
            parts = entry[1]
            del self._chunks[chunk_id]
            return self._add_text(now, entry[0], "".join(parts[k] for k in sorted(parts)))
        for cid in [c for c, e in self._chunks.items() if now - e[2] > 2.0]:  # never completed
            sev, parts, t0 = self._chunks.pop(cid)
            self._add_text(t0, sev, "".join(parts[k] for k in sorted(parts)))
        return None

    def _add_text(self, t, severity, text) -> StatusText:
        st = StatusText(t, severity, text)
        self.texts.append(st)
        self.text_count += 1
        return st

    # -- derived values ----------------------------------------------------------------
    def get(self, name: str):
        return self.msgs.get(name)

    @property
    def armed(self) -> bool | None:
        hb = self.heartbeat
        return None if hb is None else bool(hb.base_mode & modes.MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def mode(self) -> str | None:
        hb = self.heartbeat
        return None if hb is None else modes.mode_name(hb.custom_mode, hb.base_mode)

    @property
    def home(self) -> tuple | None:
        h = self.msgs.get("HOME_POSITION")
        if h is None:
            return None
        return (h.latitude * 1e-7, h.longitude * 1e-7, h.altitude * 1e-3)

    def snapshot(self, now: float | None = None) -> dict:
        s: dict = {"sysid": self.sysid, "compid": self.compid}
        hb = self.heartbeat
        if hb is not None:
            s["autopilot"] = MAV_AUTOPILOT_NAMES.get(hb.autopilot, str(hb.autopilot))
            s["vehicle_type"] = MAV_TYPE_NAMES.get(hb.type, str(hb.type))
            s["mode"] = self.mode
            s["armed"] = self.armed
            s["disarmed"] = not self.armed
            s["system_status"] = MAV_STATE_NAMES.get(hb.system_status, str(hb.system_status))
            s["custom_mode"] = hb.custom_mode
            s["base_mode"] = hb.base_mode
        if now is not None and self.last_heartbeat_t is not None:
            s["heartbeat_age_s"] = round(now - self.last_heartbeat_t, 3)
        ext = self.msgs.get("EXTENDED_SYS_STATE")
        if ext is not None:
            ls = ext.landed_state
            s["landed_state"] = LANDED_STATE_NAMES.get(ls, str(ls))
            if ls != 0:
                s["landed"] = ls == 1
                s["in_air"] = ls in (2, 3, 4)
        elif hb is not None and not self.armed:
            s["landed"] = True  # best guess without EXTENDED_SYS_STATE: disarmed means on the ground
            s["in_air"] = False
        gp = self.msgs.get("GLOBAL_POSITION_INT")
        if gp is not None:
            s["lat"] = gp.lat * 1e-7
            s["lon"] = gp.lon * 1e-7
            s["alt_amsl"] = gp.alt * 1e-3
            s["alt"] = gp.relative_alt * 1e-3
            s["vn"], s["ve"], s["vd"] = gp.vx * 0.01, gp.vy * 0.01, gp.vz * 0.01
            s["groundspeed"] = math.hypot(s["vn"], s["ve"])
            s["climb"] = -s["vd"]
            if gp.hdg != 65535:
                s["heading"] = gp.hdg * 0.01
        vfr = self.msgs.get("VFR_HUD")
        if vfr is not None:
            s.setdefault("groundspeed", float(vfr.groundspeed))
            s.setdefault("climb", float(vfr.climb))
            s.setdefault("heading", float(vfr.heading))
            s["airspeed"] = float(vfr.airspeed)
            s["throttle"] = float(vfr.throttle)
        lp = self.msgs.get("LOCAL_POSITION_NED")
        if lp is not None:
            s["ned"] = [lp.x, lp.y, lp.z]
        att = self.msgs.get("ATTITUDE")
        if att is not None:
            s["roll"] = math.degrees(att.roll)
            s["pitch"] = math.degrees(att.pitch)
            s["yaw"] = math.degrees(att.yaw)
        home = self.home
        if home is not None:
            s["home_lat"], s["home_lon"], s["home_alt_amsl"] = home
            if "lat" in s:
                s["home_dist"] = distance_m(home[0], home[1], s["lat"], s["lon"])
        ss = self.msgs.get("SYS_STATUS")
        if ss is not None:
            present, health = ss.onboard_control_sensors_present, ss.onboard_control_sensors_health
            if present & PREARM_CHECK:
                s["prearm_ok"] = bool(health & PREARM_CHECK)
            s["sensors_unhealthy"] = [n for bit, n in ((SENSOR_GYRO, "gyro"), (SENSOR_ACCEL, "accel"),
                                                         (SENSOR_MAG, "mag"), (SENSOR_BARO, "baro"),
                                                         (SENSOR_GPS, "gps"))
                                      if present & bit and not health & bit]
            s["load_pct"] = ss.load / 10.0
            if ss.voltage_battery != 65535:
                s["voltage"] = ss.voltage_battery * 1e-3
            if ss.current_battery != -1:
                s["current"] = ss.current_battery * 0.01
            if ss.battery_remaining != -1:
                s["battery_pct"] = float(ss.battery_remaining)
        bs = self.msgs.get("BATTERY_STATUS")
        if bs is not None:
            if bs.battery_remaining != -1:
                s["battery_pct"] = float(bs.battery_remaining)
            if bs.current_battery != -1:
                s["current"] = bs.current_battery * 0.01
            cells = [c for c in bs.voltages if c != 65535]
            if cells and "voltage" not in s:
                s["voltage"] = sum(cells) * 1e-3
        gps = self.msgs.get("GPS_RAW_INT")
        if gps is not None:
            s["gps_fix"] = gps.fix_type
            s["gps_fix_name"] = GPS_FIX_NAMES.get(gps.fix_type, str(gps.fix_type))
            s["sats"] = gps.satellites_visible if gps.satellites_visible != 255 else None
            s["eph_m"] = gps.eph * 0.01 if gps.eph != 65535 else None
        mc = self.msgs.get("MISSION_CURRENT")
        if mc is not None:
            s["mission_seq"] = mc.seq
            total = getattr(mc, "total", 0)
            state = getattr(mc, "mission_state", 0)
            s["mission_total"] = total
            s["mission_state"] = MISSION_STATE_NAMES.get(state, str(state))
            s["mission_done"] = state == 5
        st = self.msgs.get("SYSTEM_TIME")
        if st is not None:
            s["time_boot_s"] = st.time_boot_ms * 1e-3
        if self.texts:
            s["last_text"] = self.texts[-1].text
        return s
