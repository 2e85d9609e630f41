"""Time control for tests and scripts: a vehicle (sim + fcu processes) you can pause, step and run.

    with SimVehicle(airframe="luukkonen", seed=1) as v:      # starts paused at vehicle time 0
        v.run_for(1.0)                                       # exactly 250 control periods
        v.command(MAV_CMD_COMPONENT_ARM_DISARM, 1)
        v.run_until(lambda v: v.estimate()["alt_m"] > 4.5, timeout_s=20)
        v.step(10)                                           # exactly 10 x 4 ms
        print(v.time_s, v.truth(), v.estimate())

Everything goes over MAVLink to the fcu (an extra `udpin` endpoint on a kernel-chosen
port), which relays the time-control command to the sim: COMMAND_LONG SIM_CONTROL_CMD
(iolib.wire, MAV_CMD_USER_1) with param1 = 0 run / 1 pause / 2 step param2 periods, param3 = speed
factor (NaN keeps it); the final COMMAND_ACK comes when the action is done and carries
the vehicle time in ms in result_param2. A mavsdk script can send the same command (see
README). Disturbances for scenarios: COMMAND_LONG SIM_DISTURB_CMD (iolib.wire).

Pausing never changes a flight: the sim is the clock, and a paused lockstep vehicle
simply does not advance, so a run stepped in pieces is identical to an uninterrupted one.

Snapshots: `snapshot(path)` saves the complete state of both processes at the current
(paused) step into one file, `restore(path)` continues from such a file (this vehicle's or
another's of the same airframe, or a MilVehicle's), `reset()` goes back to the state just
after start; all three over COMMAND_LONG SNAPSHOT_CMD (iolib.wire), in the vehicle's own
snapshot directory (a private one per SimVehicle). The step logs are cut back to the restored
time, so they hold the history of the vehicle as it now stands.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import time

os.environ.setdefault("MAVLINK20", "1")
# mavutil loads its default dialect at import ("all": ~50 ms); ours is common (PX4's), and every
# connection here names it. A dialect the caller chose stays.
os.environ.setdefault("MAVLINK_DIALECT", "common")
from pymavlink import mavutil  # noqa: E402

from fcuemu.iolib import snapshot as snap  # noqa: E402
from fcuemu.iolib.wire import (DISTURB_FAULT, DISTURB_WIND, FAILURE_TYPES, FAILURE_UNITS,  # noqa: E402
                               LINK_CONTROL_CMD, SIM_CONTROL_CMD, SIM_DISTURB_CMD, SIM_PAUSE, SIM_RUN, SIM_STEP,
                               SNAPSHOT_CMD, SNAPSHOT_LOAD, SNAPSHOT_RESET, SNAPSHOT_SAVE)

from .launcher import ProcessGroup  # noqa: E402
from .vehicle_spec import VehicleSpec, start_vehicle  # noqa: E402

CLIENT_SYSID, CLIENT_COMPID = 250, 191
RESTORE_SLOT = 999_999  # where restore(path) puts the file it loads
m = mavutil.mavlink
_EARTH_R = 6378137.0


class VehicleError(RuntimeError):
    pass


def local_ned_target_args(time_boot_ms, sysid, pos_ned_m, vel_ned_m_s, yaw_rad) -> tuple:
    """SET_POSITION_TARGET_LOCAL_NED arguments: position, velocity (NaN = unused), yaw (NaN = unused)."""
    mask = (1 << 6) | (1 << 7) | (1 << 8) | (1 << 11)  # no acceleration, no yaw rate
    if any(math.isnan(v) for v in vel_ned_m_s):
        mask |= (1 << 3) | (1 << 4) | (1 << 5)
        vel_ned_m_s = (0.0, 0.0, 0.0)
    if math.isnan(yaw_rad):
        mask |= 1 << 10
        yaw_rad = 0.0
    return (time_boot_ms, sysid, 1, m.MAV_FRAME_LOCAL_NED, mask, *pos_ned_m, *vel_ned_m_s, 0, 0, 0, yaw_rad, 0)


def attitude_target_args(time_boot_ms, sysid, roll_rad, pitch_rad, yaw_rad, thrust) -> tuple:
    """SET_ATTITUDE_TARGET arguments: an attitude (no body rates) and thrust (NaN = hover thrust)."""
    from fcuemu.fcu.control.attitude import euler_to_quat

    mask = 1 | 2 | 4  # ignore the body rates
    if math.isnan(thrust):
        mask |= 64
        thrust = 0.0
    return (time_boot_ms, sysid, 1, mask, list(euler_to_quat(roll_rad, pitch_rad, yaw_rad)), 0.0, 0.0, 0.0, thrust)


def failure_numbers(unit, ftype) -> tuple[int, int]:
    """(FAILURE_UNIT, FAILURE_TYPE) from MAVLink numbers or their names ("gps", "off")."""
    u = FAILURE_UNITS[unit] if isinstance(unit, str) else int(unit)
    t = FAILURE_TYPES[ftype] if isinstance(ftype, str) else int(ftype)
    return u, t


class SimVehicle:
    def __init__(self, spec: VehicleSpec | None = None, *, start_paused: bool = True, **spec_kw):
        spec_kw.setdefault("instance", "auto")
        spec_kw.setdefault("speed", 0.0)
        self.spec = spec or VehicleSpec(**spec_kw)
        self.spec.start_paused = start_paused
        self.spec.mavlink = list(self.spec.mavlink) + ["udpin:127.0.0.1:0"]
        self._link_name = f"extra{len(self.spec.mavlink) - 1}"
        self.group = ProcessGroup()
        self.running = None
        self.conn = None
        self.period_us = 4000
        self.time_us = 0
        self.paused = start_paused
        self.sysid = None
        self._texts: list = []
        self._own_snapshot_dir = None
        if self.spec.snapshot_dir is None:  # a private snapshot directory, gone with the vehicle
            self.spec.snapshot_dir = self._own_snapshot_dir = tempfile.mkdtemp(prefix="fcuemu-state-")

    # -- life cycle -----------------------------------------------------------------
    def __enter__(self) -> "SimVehicle":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self) -> None:
        try:
            self.running = start_vehicle(self.spec, self.group)
            self.sysid = self.running.sysid
            port = self.running.link_port(self._link_name)
            self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=CLIENT_SYSID,
                                                   source_component=CLIENT_COMPID, dialect="common")
            if self.spec.signing_key:  # a signing vehicle answers only signed commands (pymavlink signs)
                from fcuemu.iolib.signing import key_from_text

                self.conn.setup_signing(key_from_text(self.spec.signing_key), sign_outgoing=True,
                                        allow_unsigned_callback=lambda mav, msg_id: True)
            self.conn.mav.heartbeat_send(m.MAV_TYPE_ONBOARD_CONTROLLER, m.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            # Ask for a HEARTBEAT now rather than wait for the 1 Hz one (up to a second of every start).
            self.conn.mav.command_long_send(self.sysid, 1, m.MAV_CMD_REQUEST_MESSAGE, 0,
                                            m.MAVLINK_MSG_ID_HEARTBEAT, 0, 0, 0, 0, 0, 0)
            if self.conn.wait_heartbeat(timeout=10) is None:
                raise VehicleError("no heartbeat from the fcu on its time-control endpoint")
        except BaseException:
            self.stop()
            raise

    def stop(self, grace_s: float = 2.0) -> None:
        """SIGTERM the processes; SIGKILL what is left after `grace_s` (ProcessGroup.stop)."""
        if self.conn is not None:
            self.conn.close()
            self.conn = None
        self.group.stop(grace_s)
        if self._own_snapshot_dir is not None:
            shutil.rmtree(self._own_snapshot_dir, ignore_errors=True)

    def check_alive(self) -> None:
        failure = self.group.poll_failure()
        if failure:
            raise VehicleError(failure)

    @property
    def time_s(self) -> float:
        return self.time_us / 1e6

    @property
    def log_dir(self):
        return self.spec.log_dir

    # -- MAVLink helpers ------------------------------------------------------------------
    def recv(self, msg_type, timeout_s: float = 5.0, condition=None):
        """The next message of a type (str or list) from our vehicle, or VehicleError after timeout.

        STATUSTEXTs seen on the way are kept (`texts()`), whatever is being waited for.
        """
        types = {msg_type} if isinstance(msg_type, str) else set(msg_type)
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                self.check_alive()
                raise VehicleError(f"no {msg_type} within {timeout_s:.1f} s")
            msg = self.conn.recv_match(blocking=True, timeout=min(remaining, 0.5))
            if msg is None:
                self.check_alive()
                continue
            if msg.get_srcSystem() != self.sysid or msg.get_srcComponent() != 1:
                continue
            mtype = msg.get_type()
            if mtype == "STATUSTEXT":
                self._on_text(msg)
            if mtype in types and (condition is None or condition(msg)):
                return msg

    def _on_text(self, msg) -> None:
        """A STATUSTEXT, or a chunk of a long one (MAVLink 2 id / chunk_seq: a chunk of under 50
        characters ends it)."""
        text = msg.text
        if getattr(msg, "id", 0):
            self._chunks = getattr(self, "_chunks", {})
            parts = self._chunks.setdefault(msg.id, [])
            parts.append(text)
            if len(text) >= 50:
                return
            text = "".join(self._chunks.pop(msg.id))
        self._texts.append((self.time_us / 1e6, msg.severity, text))

    def texts(self) -> list:
        """STATUSTEXTs received so far: (vehicle time s when seen, severity, text)."""
        return list(self._texts)

    def command(self, command: int, *params, timeout_s: float = 5.0, accept=None) -> int:
        """COMMAND_LONG to the vehicle; returns the final MAV_RESULT (IN_PROGRESS extends the wait).
        `accept(ack)`: False for a final ACK that cannot be this exchange's (see `step`)."""
        p = [float(v) for v in params] + [math.nan] * (7 - len(params))
        return self._exchange(command, lambda confirmation: self.conn.mav.command_long_send(
            self.sysid, 1, command, confirmation, *p), timeout_s, accept)

    def command_int(self, command: int, frame: int, p1, p2, p3, p4, x: int, y: int, z: float,
                    timeout_s: float = 5.0) -> int:
        """COMMAND_INT (e.g. DO_REPOSITION); returns the final MAV_RESULT."""
        return self._exchange(command, lambda _: self.conn.mav.command_int_send(
            self.sysid, 1, frame, command, 0, 0, float(p1), float(p2), float(p3), float(p4), int(x), int(y),
            float(z)), timeout_s)

    def _drain(self) -> None:
        """Drop what is queued from before an exchange (e.g. the late answer to a re-sent copy of the
        last command, which a new exchange would take for its own), keeping the STATUSTEXTs."""
        while True:
            msg = self.conn.recv_match(blocking=False)
            if msg is None:
                return
            if msg.get_type() == "STATUSTEXT" and msg.get_srcSystem() == self.sysid:
                self._texts.append((self.time_us / 1e6, msg.severity, msg.text))

    def _exchange(self, command: int, send, timeout_s: float, accept=None) -> int:
        """Send, and re-send each second (as a ground station does: an answer can be lost) until
        the final COMMAND_ACK; `send(confirmation)`. A loaded machine can make the re-sent copy's
        answer (the same final result, from the vehicle's memory of it) arrive after the first:
        the queue is drained before a new exchange, and `accept` can refuse an ACK besides."""
        self._drain()
        confirmation = 0
        deadline = time.monotonic() + timeout_s
        while True:
            send(confirmation)
            try:
                ack = self.recv("COMMAND_ACK", min(1.0, max(0.05, deadline - time.monotonic())),
                                lambda a: a.command == command and a.result != m.MAV_RESULT_IN_PROGRESS
                                and (accept is None or accept(a)))
            except VehicleError:
                self.check_alive()  # a process that died ends the exchange now, not at its deadline
                if time.monotonic() >= deadline:
                    raise VehicleError(f"command {command}: no final COMMAND_ACK within {timeout_s:.1f} s")
                confirmation = min(255, confirmation + 1)
                continue
            self._last_ack = ack
            return ack.result

    def _sim_control(self, action: int, n: float = math.nan, speed: float = math.nan, timeout_s: float = 10.0,
                     accept=None) -> None:
        result = self.command(SIM_CONTROL_CMD, action, n, speed, timeout_s=timeout_s, accept=accept)
        if result != m.MAV_RESULT_ACCEPTED:
            raise VehicleError(f"time control (action {action}) refused: MAV_RESULT {result}")

    # -- time control -----------------------------------------------------------------------
    def pause(self) -> None:
        self._sim_control(SIM_PAUSE)
        self.paused = True
        self.time_us = self._last_ack.result_param2 * 1000

    def resume(self) -> None:
        self._sim_control(SIM_RUN)
        self.paused = False

    def set_speed(self, factor: float) -> None:
        self.command(SIM_CONTROL_CMD, math.nan, math.nan, float(factor))
        self.spec.speed = factor

    def step(self, n: int = 1) -> None:
        """Exactly n control periods (vehicle time advances by n x 4 ms), then paused."""
        if n < 0:
            raise ValueError("step(n) needs n >= 0")
        # Generous wall budget: n periods at the pacing speed (or, as fast as possible, at >= 2x).
        vehicle_s = n * self.period_us / 1e6
        budget = 10.0 + 1.5 * vehicle_s / (self.spec.speed if self.spec.speed > 0 else 2.0)
        start_ms = self.time_us / 1000
        # An ACK still at the start time belongs to the step before (a re-sent copy's late answer).
        self._sim_control(SIM_STEP, float(n), timeout_s=budget,
                          accept=lambda a: n == 0 or a.result != m.MAV_RESULT_ACCEPTED or a.result_param2 > start_ms + 0.5)
        self.paused = True
        self.time_us += n * self.period_us
        reported_ms = self._last_ack.result_param2
        if reported_ms * 1000 != self.time_us:  # pause and step are exact (sim/commands.py)
            raise VehicleError(f"vehicle time {reported_ms} ms, expected {self.time_us / 1000:.0f} ms")

    def run_for(self, seconds: float) -> None:
        self.step(int(round(seconds * 1e6 / self.period_us)))

    def run_to(self, t_us: int) -> None:
        """Advance to vehicle time t_us (a multiple of the period), paused there."""
        n = (t_us - self.time_us) // self.period_us
        if n > 0:
            self.step(n)

    def run_until(self, condition, timeout_s: float, chunk_periods: int = 25) -> float:
        """Step in chunks until `condition(self)` holds (or the vehicle time `condition` in s is reached).

        `timeout_s` is in vehicle seconds (deterministic); returns the vehicle time in s.
        """
        if not callable(condition):
            self.run_to(int(round(float(condition) * 1e6)))
            return self.time_s
        end = self.time_us + int(timeout_s * 1e6)
        while not condition(self):
            if self.time_us >= end:
                raise VehicleError(f"condition not met within {timeout_s} s of vehicle time")
            self.step(min(chunk_periods, max(1, (end - self.time_us) // self.period_us)))
        return self.time_s

    # -- snapshots ------------------------------------------------------------------------------
    def _snapshot_cmd(self, action: int, slot: int = 0) -> int:
        n_texts = len(self._texts)
        result = self.command(SNAPSHOT_CMD, action, float(slot), timeout_s=10.0)
        if result != m.MAV_RESULT_ACCEPTED:
            said = [t for _, _, t in self._texts[n_texts:]]
            raise VehicleError(said[-1] if said else f"snapshot action {action} refused: MAV_RESULT {result}")
        return self._last_ack.result_param2 * 1000

    def snapshot(self, path: str | None = None, slot: int = 0) -> str:
        """Save the complete state now into slot `slot` of the vehicle's snapshot directory; with
        `path`, also to that file. Returns the file's path."""
        t_us = self._snapshot_cmd(SNAPSHOT_SAVE, slot)
        if self.paused:
            self.time_us = t_us
        src = snap.slot_path(self.spec.snapshot_dir, slot)
        if path is None:
            return src
        with open(src, "rb") as f:
            meta, parts = snap.unpack(f.read(), src)
        snap.write(path, meta, parts)
        return path

    def restore(self, source) -> float:
        """Continue from a snapshot: a file path, or a slot number of this vehicle's. A file is
        checked here first (format, integrity, airframe); anything wrong raises SnapshotError or
        VehicleError with one line, and the vehicle is unchanged. Paused at the snapshot's time,
        which is returned (s)."""
        slot = source
        if not isinstance(source, int):
            meta, parts = snap.read(source)
            snap.check_airframe(meta, self._airframe_name(), source)
            slot = RESTORE_SLOT
            snap.write(snap.slot_path(self.spec.snapshot_dir, slot), meta, parts, durable=False)
        self.time_us = self._snapshot_cmd(SNAPSHOT_LOAD, slot)
        self.paused = True
        return self.time_s

    def _airframe_name(self) -> str:
        if getattr(self, "_airframe", None) is None:
            from fcuemu.sim.airframe import load_airframe

            self._airframe = load_airframe(self.spec.airframe).name
        return self._airframe

    def reset(self) -> None:
        """Back to the state just after start (vehicle time 0, paused)."""
        self.time_us = self._snapshot_cmd(SNAPSHOT_RESET)
        self.paused = True

    # -- disturbances -------------------------------------------------------------------------
    def set_wind(self, wind_ned_m_s, gust_std_m_s: float = 0.0) -> None:
        n, e, d = wind_ned_m_s
        if self.command(SIM_DISTURB_CMD, DISTURB_WIND, n, e, d, gust_std_m_s) != m.MAV_RESULT_ACCEPTED:
            raise VehicleError("wind refused")

    def set_fault(self, fault_id: int, value: float) -> None:
        if self.command(SIM_DISTURB_CMD, DISTURB_FAULT, fault_id, value) != m.MAV_RESULT_ACCEPTED:
            raise VehicleError(f"fault {fault_id} refused")

    def inject_failure(self, unit, ftype, instance: int = 0) -> int:
        """MAV_CMD_INJECT_FAILURE (needs SYS_FAILURE_EN = 1): unit and type as MAVLink numbers or names
        ("gps", "off"; iolib.wire.FAILURE_UNITS / FAILURE_TYPES); returns the MAV_RESULT."""
        return self.command(m.MAV_CMD_INJECT_FAILURE, *failure_numbers(unit, ftype), instance)

    # -- the communication link (an emulated one: a link spec on the fcu side) --------------------
    def link_index(self, name: str) -> int:
        """The fcu's number for a link by name (api, gcs, extra0, ...), as LINK_CONTROL_CMD wants it."""
        names = list(self.running.fcu_ready["links"])
        if name not in names:
            raise VehicleError(f"no link {name!r} (links: {', '.join(names)})")
        return names.index(name)

    def _link_control(self, name: str, action: int, *params) -> None:
        result = self.command(LINK_CONTROL_CMD, action, self.link_index(name), *params)
        if result != m.MAV_RESULT_ACCEPTED:
            raise VehicleError(f"link control {action} on {name} refused: MAV_RESULT {result}")

    def link_down(self, name: str, seconds: float | None = None) -> None:
        """Take an emulated link down (for `seconds` of vehicle time, or until link_up)."""
        self._link_control(name, 1, 0.0 if seconds is None else float(seconds))

    def link_up(self, name: str) -> None:
        self._link_control(name, 0)

    def link_set(self, name: str, *, loss=math.nan, burst=math.nan, latency_ms=math.nan, jitter_ms=math.nan,
                 baud=math.nan) -> None:
        """Change an emulated link's knobs at run time (NaN keeps a value)."""
        self._link_control(name, 2, loss, burst, latency_ms, jitter_ms, baud)

    # -- inputs a companion computer would send ---------------------------------------------------
    def offboard_local(self, pos_ned_m, vel_ned_m_s, yaw_rad) -> None:
        """SET_POSITION_TARGET_LOCAL_NED (LOCAL_NED): position, velocity (NaN = unused) and yaw."""
        self.conn.mav.set_position_target_local_ned_send(
            *local_ned_target_args(self.time_us // 1000, self.sysid, pos_ned_m, vel_ned_m_s, yaw_rad))

    def offboard_attitude(self, roll_rad, pitch_rad, yaw_rad, thrust) -> None:
        """SET_ATTITUDE_TARGET: attitude and collective thrust (NaN = the vehicle's hover thrust)."""
        self.conn.mav.set_attitude_target_send(
            *attitude_target_args(self.time_us // 1000, self.sysid, roll_rad, pitch_rad, yaw_rad, thrust))

    def upload_mission(self, items, timeout_s: float = 10.0) -> None:
        """The MAVLink mission protocol (client side): MISSION_COUNT, answer each request, final ACK.

        `items`: tuples (seq, frame, command, p1, p2, p3, p4, x, y, z).
        """
        n = len(items)
        self.conn.mav.mission_count_send(self.sysid, 1, n, m.MAV_MISSION_TYPE_MISSION)
        deadline = time.monotonic() + timeout_s
        while True:
            msg = self.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                            max(0.1, deadline - time.monotonic()))
            if msg.get_type() == "MISSION_ACK":
                if msg.type != m.MAV_MISSION_ACCEPTED:
                    raise VehicleError(f"mission upload refused: MAV_MISSION_RESULT {msg.type}")
                return
            seq, frame, cmd, p1, p2, p3, p4, x, y, z = items[msg.seq]
            self.conn.mav.mission_item_int_send(self.sysid, 1, seq, frame, cmd, 0, 1, p1, p2, p3, p4, x, y, z,
                                                m.MAV_MISSION_TYPE_MISSION)

    # -- state ------------------------------------------------------------------------------------
    def request(self, msg_name: str, timeout_s: float = 5.0):
        """REQUEST_MESSAGE and the answer (the vehicle's current value of that message)."""
        msg_id = getattr(m, f"MAVLINK_MSG_ID_{msg_name}")
        self.conn.recv_match(type=msg_name, blocking=False)  # drop a stale one queued before the request
        self.conn.mav.command_long_send(self.sysid, 1, m.MAV_CMD_REQUEST_MESSAGE, 0, msg_id, 0, 0, 0, 0, 0, 0)
        return self.recv(msg_name, timeout_s)

    def truth(self) -> dict:
        """The sim's ground truth (HIL_STATE_QUATERNION relayed by the fcu), with NED relative to home."""
        t = self.request("HIL_STATE_QUATERNION")
        lat, lon, alt = t.lat * 1e-7, t.lon * 1e-7, t.alt * 1e-3
        h = self.spec.home
        n = math.radians(lat - h[0]) * _EARTH_R
        e = math.radians(lon - h[1]) * _EARTH_R * math.cos(math.radians(h[0]))
        return {"time_us": t.time_usec, "lat_deg": lat, "lon_deg": lon, "alt_amsl_m": alt,
                "pos_ned_m": (n, e, h[2] - alt), "alt_m": alt - h[2], "q_wxyz": tuple(t.attitude_quaternion),
                "rates_frd_rad_s": (t.rollspeed, t.pitchspeed, t.yawspeed),
                "vel_ned_m_s": (t.vx * 0.01, t.vy * 0.01, t.vz * 0.01)}

    def estimate(self) -> dict:
        """The firmware's estimate now: local position/velocity, attitude, relative altitude."""
        lp = self.request("LOCAL_POSITION_NED")
        att = self.request("ATTITUDE")
        gp = self.request("GLOBAL_POSITION_INT")
        return {"pos_ned_m": (lp.x, lp.y, lp.z), "vel_ned_m_s": (lp.vx, lp.vy, lp.vz),
                "euler_rad": (att.roll, att.pitch, att.yaw), "alt_m": gp.relative_alt * 1e-3,
                "time_boot_ms": lp.time_boot_ms}

    def status(self) -> dict:
        hb = self.request("HEARTBEAT")
        ext = self.request("EXTENDED_SYS_STATE")
        return {"armed": bool(hb.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED), "custom_mode": hb.custom_mode,
                "landed_state": ext.landed_state, "system_status": hb.system_status}

    def set_param(self, name: str, value, timeout_s: float = 5.0):
        """PARAM_SET (PX4 bytewise encoding for INT32) and the echoed value."""
        import struct

        if isinstance(value, int):
            raw = struct.unpack("<f", struct.pack("<i", value))[0]
            ptype = m.MAV_PARAM_TYPE_INT32
        else:
            raw, ptype = float(value), m.MAV_PARAM_TYPE_REAL32
        self.conn.mav.param_set_send(self.sysid, 1, name.encode(), raw, ptype)
        return self.recv("PARAM_VALUE", timeout_s, lambda p: p.param_id == name)
