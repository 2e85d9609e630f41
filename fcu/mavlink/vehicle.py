"""The vehicle side of MAVLink: what mavsdk, QGroundControl and `gcs` talk to.

One VehicleInterface serves every GCS/API link. It dispatches what arrives (commands,
parameters, missions, offboard and manual input, heartbeats, time sync, radio status,
signing set-up) and relays time-control commands to the sim; the links themselves (rate
control, emulation, signing, link control) live in links.py, the outgoing streams in
telemetry.py. Messages addressed to another system (or another component of ours) are
ignored, as a router would.
"""

from __future__ import annotations

import math
import time

from fcuemu.iolib.wire import (DISTURB_FAILURE, SIM_COMMANDS, SIM_CONTROL_CMD, SIM_DISTURB_CMD,
                               SIM_STEP, SNAPSHOT_CMD)

from ..commander.result import ACCEPTED, DENIED, IN_PROGRESS, UNSUPPORTED, CommandResult
from ..topics import ManualControl
from . import commands, failure
from .dialect import mavlink as m
from .endpoint import HARNESS_ACKS
from .links import Links
from .linkspec import LinkConfig
from .mission import MissionServer
from .offboard import OffboardHandler
from .params import ParamServer
from .services import Services
from .telemetry import Telemetry

WALL_HEARTBEAT_S = 1.0
RETRANSMIT_MEMORY_S = 3.0
INJECT_FAILURE = m.MAV_CMD_INJECT_FAILURE
# What still crosses a ground link without signal (failure mavlink_signal off): the test harness's
# commands (time control, disturbances, link control, failure injection) and their acks (endpoint.py).
HARNESS_COMMANDS = HARNESS_ACKS


class VehicleInterface:
    def __init__(self, fw, endpoints, *, sysid: int, airframe: str = "", forward_to_sim=None,
                 clock_utc_us=None, onboard_links=("api",), link_config: LinkConfig | None = None, state=None):
        self.fw = fw
        self.sysid = sysid
        self.airframe = airframe
        self.sched = None
        self.telemetry = None
        self.links = Links(endpoints, clock_us=lambda: fw.time_us, statustext=self.statustext,
                           onboard_links=onboard_links, link_config=link_config)
        self.telemetry = Telemetry(fw, self.links, sysid=sysid, clock_utc_us=clock_utc_us, load_pct=self._load_pct)
        self._forward_to_sim = forward_to_sim
        self.params = ParamServer(fw.params, self.statustext)
        self.params.broadcast = self.links.broadcast
        self.missions = MissionServer(fw.mission, self.statustext, self.telemetry.mission_current, fw.fence, fw.rally)
        self.offboard = OffboardHandler(fw, self.statustext)
        self._sim_requests: list = []  # (endpoint, (sysid, compid), command, sim command, decision) awaiting the sim
        self.snapshots = None  # the SnapshotService (snapshots.py), when the process offers them
        self._recent: dict = {}  # (src, command) -> (wall time, CommandResult)
        self.handlers = {
            "HEARTBEAT": self._on_heartbeat,
            "COMMAND_LONG": self._on_command,
            "COMMAND_INT": self._on_command,
            "PARAM_REQUEST_LIST": self._on_param,
            "PARAM_REQUEST_READ": self._on_param,
            "PARAM_SET": self._on_param,
            "TIMESYNC": self._on_timesync,
            "PING": self._on_ping,
            "MANUAL_CONTROL": self._on_manual,
            "FOLLOW_TARGET": self._on_follow_target,
            "RADIO_STATUS": self.links.on_radio_status,
            "SETUP_SIGNING": self.links.on_setup_signing,
        }
        for name in MissionServer.MESSAGES:
            self.handlers[name] = self._on_mission
        for name in OffboardHandler.MESSAGES:
            self.handlers[name] = self.offboard.handle
        # Logs, log download, FTP, shell, calibration (services.py); `state`: the state folder (fcu/storage.py).
        self.services = Services(self, state)
        self.handlers.update(self.services.handlers())

    # -- the tasks of the table (fcu/tasks.py) that are ours ------------------------------------
    def tasks(self) -> dict:
        out = {"telemetry": self.task_telemetry}
        if self.links.emulated:
            out["link_emu"] = self.task_link_emu
        out.update(self.services.tasks())
        return out

    def task_telemetry(self, t_us: int) -> None:
        self.telemetry.task(t_us)
        self.params.tick()
        if self.missions.active:
            self.missions.tick(time.monotonic())

    def task_link_emu(self, t_us: int) -> None:
        self.links.pump_emulated(t_us, self.handle)

    def _load_pct(self) -> float:
        if self.sched is None:
            return 0.0
        return self.sched.load_pct()

    # -- outgoing ---------------------------------------------------------------------
    def statustext(self, severity: int, text: str) -> None:
        if self.telemetry is not None:
            self.telemetry.statustext(severity, text)

    def flush_events(self) -> None:
        self.telemetry.flush_events()

    def send_heartbeats(self) -> None:
        self.telemetry.send_heartbeats()

    def wall_tick(self, now: float) -> None:
        """Wall-clock duties: at least 1 Hz heartbeats (a paused vehicle stays connected).

        Not on an emulated link: its radio lives in vehicle time (a frame leaves only as vehicle
        time advances), and a wall-clock frame there would make what the link delivers depend on
        how fast the machine ran, not only on the seed."""
        hb = None
        for ls in self.links:
            if ls.emu is None and now - ls.last_heartbeat_wall >= WALL_HEARTBEAT_S:
                if hb is None:
                    hb = self.telemetry.heartbeat()
                ls.ep.send(hb)
                ls.last_heartbeat_wall = now
        self.flush_events()
        self.params.tick()
        self.missions.tick(now)
        self.links.wall_tick(now)
        cutoff = now - RETRANSMIT_MEMORY_S
        for key in [k for k, (t, _) in self._recent.items() if t < cutoff]:
            del self._recent[key]

    def close(self) -> None:
        self.services.close()
        self.links.close()

    # -- input -------------------------------------------------------------------
    def _for_us(self, msg) -> bool:
        ts = getattr(msg, "target_system", 0)
        if ts not in (0, self.sysid):
            return False
        tc = getattr(msg, "target_component", 0)
        return tc in (0, 1)

    def handle(self, ep, msgs) -> None:
        lost = getattr(ep, "signal_lost", False)
        for msg in msgs:
            mtype = msg.get_type()
            if lost and not (mtype in ("COMMAND_LONG", "COMMAND_INT") and msg.command in HARNESS_COMMANDS):
                continue  # (failure mavlink_signal off) nothing arrives
            h = self.handlers.get(mtype)
            if h is not None and self._for_us(msg):
                h(ep, msg)

    def _on_heartbeat(self, ep, msg) -> None:
        if msg.type == m.MAV_TYPE_GCS:
            self.fw.commander.gcs_heartbeat(self.fw.time_us)

    def _on_param(self, ep, msg) -> None:
        self.params.handle(ep, msg)

    def _on_mission(self, ep, msg) -> None:
        self.missions.handle(ep, msg, time.monotonic())

    def _on_timesync(self, ep, msg) -> None:
        if msg.tc1 == 0:  # a request: answer with our (vehicle) time in ns
            ep.send(m.MAVLink_timesync_message(self.fw.time_us * 1000 + 1, msg.ts1))

    def _on_ping(self, ep, msg) -> None:
        if msg.target_system == 0:
            ep.send(m.MAVLink_ping_message(msg.time_usec, msg.seq, msg.get_srcSystem(), msg.get_srcComponent()))

    def _on_manual(self, ep, msg) -> None:
        if msg.target != self.sysid:
            return
        self.fw.set_manual(ManualControl(self.fw.time_us, msg.x / 1000.0, msg.y / 1000.0,
                                         max(0.0, msg.z / 1000.0), msg.r / 1000.0))

    def _on_follow_target(self, ep, msg) -> None:
        """FOLLOW_TARGET (MAVSDK follow_me, a GCS's GPS): a target report; one that is no position is dropped
        (PX4 fuses no position with NaN in it). est_capabilities is not looked at, as by PX4."""
        if not (-900_000_000 <= msg.lat <= 900_000_000 and -1_800_000_000 <= msg.lon <= 1_800_000_000):
            return
        if not math.isfinite(msg.alt):
            return
        self.fw.put_follow_target(msg.lat * 1e-7, msg.lon * 1e-7, msg.alt, tuple(msg.vel[:3]))

    def on_truth(self, msg) -> None:
        self.telemetry.truth = msg

    # -- commands --------------------------------------------------------------------
    def _ack(self, ep, cmd_id: int, result: int, src, progress: int = 0, param2: int = 0) -> None:
        ep.send(m.MAVLink_command_ack_message(cmd_id, result, progress, param2, src[0], src[1]))

    def _on_command(self, ep, c) -> None:
        src = (c.get_srcSystem(), c.get_srcComponent())
        key = (src, c.command)
        confirmation = getattr(c, "confirmation", 0)
        if not confirmation:
            self._recent.pop(key, None)  # a new command, not a retransmission of the last one
        elif key in self._recent:
            self._ack(ep, c.command, self._recent[key][1].code, src)
            return
        if c.command in SIM_COMMANDS:
            self._relay_sim_control(ep, c, src)
            return
        if c.command == SNAPSHOT_CMD and self.snapshots is not None:
            self.snapshots.command(ep, c, src)
            return
        t_us = self.fw.time_us
        if c.command == INJECT_FAILURE:
            self._inject_failure(ep, c, src)
            return
        if c.command in commands.HANDLERS:
            result = commands.HANDLERS[c.command](self.fw, c, t_us)
        elif c.command in commands.REPLY_HANDLERS:
            result = commands.REPLY_HANDLERS[c.command](self, c, t_us, ep, src)
        else:
            result = CommandResult(UNSUPPORTED, "")
        self._recent[key] = (time.monotonic(), result)
        if result.code == IN_PROGRESS:
            return
        self._ack(ep, c.command, result.code, src)
        if result.code != ACCEPTED and result.reason:
            self.statustext(2 if result.code == DENIED else 4, result.reason)
        self.flush_events()

    def finish_command(self, ep, src, command: int, result: CommandResult, param2: int = 0) -> None:
        """The final answer to a command that took a while (snapshots): ack, remember, say why not."""
        self._recent[(src, command)] = (time.monotonic(), result)
        if result.code != ACCEPTED and result.reason:  # the reason first: a client may stop at the ack
            self.statustext(2 if result.code == DENIED else 4, result.reason)
        self.flush_events()
        self._ack(ep, command, result.code, src, 0, param2)

    def time_jump(self, old_us: int) -> None:
        """Vehicle time jumped from old_us (a snapshot restored): every stream restarts at the new
        time and goes out once at once (HEARTBEAT first, home, mission state), so that clients see
        the restored vehicle even while it stands paused."""
        self.links.time_jump(old_us, self.fw.time_us)
        self.telemetry.time_jump()
        self.send_heartbeats()
        self.telemetry.task(self.fw.time_us)

    # -- time control relay -------------------------------------------------------------
    def _relay_sim_control(self, ep, c, src) -> None:
        pending = [r for r in self._sim_requests if r[1] == src and r[2] == c.command]
        if pending and getattr(c, "confirmation", 0):
            self._ack(ep, c.command, IN_PROGRESS, src)  # still working on the first copy
            return
        if self._forward_to_sim is None:
            self._ack(ep, c.command, UNSUPPORTED, src)
            return
        self._sim_requests.append((ep, src, c.command, c.command, None))
        self._forward_to_sim(m.MAVLink_command_long_message(0, 0, c.command, 0, c.param1, c.param2, c.param3,
                                                            c.param4, c.param5, c.param6, c.param7))
        if c.command == SIM_CONTROL_CMD and c.param1 == SIM_STEP:  # a step: tell the client it may take a while
            self._ack(ep, c.command, IN_PROGRESS, src)

    def on_sim_ack(self, ack) -> None:
        for i, (ep, src, command, sim_command, decision) in enumerate(self._sim_requests):
            if sim_command == ack.command:
                break
        else:
            return
        del self._sim_requests[i]
        self._recent[(src, command)] = (time.monotonic(), CommandResult(ack.result))
        self._ack(ep, command, ack.result, src, 0, ack.result_param2)
        if decision is not None:  # a failure injection the sim answered
            if ack.result == ACCEPTED:
                failure.announce(self.fw, decision, ACCEPTED)
            else:
                unit, ftype, instance = decision.sim
                self.statustext(2 if ack.result == DENIED else 4, f"Failure injection: the simulator refused "
                                f"{failure.describe(unit, ftype, instance)} (MAV_RESULT {ack.result})")
            self.flush_events()

    # -- failure injection ---------------------------------------------------------------
    def _inject_failure(self, ep, c, src) -> None:
        """MAV_CMD_INJECT_FAILURE (fcu/mavlink/failure.py): refused, applied on our links, or relayed."""
        if any(r[1] == src and r[2] == INJECT_FAILURE for r in self._sim_requests):
            self._ack(ep, c.command, IN_PROGRESS, src)  # a retransmission while the sim works on it
            return
        d = failure.decide(self.fw, c, len(list(self.links)))
        if d.sim is not None and self._forward_to_sim is not None:
            unit, ftype, instance = d.sim
            self._sim_requests.append((ep, src, c.command, SIM_DISTURB_CMD, d))
            self._forward_to_sim(m.MAVLink_command_long_message(0, 0, SIM_DISTURB_CMD, 0, DISTURB_FAILURE, unit, ftype,
                                                                instance, 0, 0, 0))
            return
        result = d.result if d.sim is None else CommandResult(UNSUPPORTED, "Failure injection: no simulator")
        self._recent[(src, c.command)] = (time.monotonic(), result)
        self._ack(ep, c.command, result.code, src)
        if result.code != ACCEPTED and result.reason:
            self.statustext(2 if result.code == DENIED else 4, result.reason)
        failure.announce(self.fw, d, result.code)
        self.apply_link_failures()
        self.flush_events()

    def apply_link_failures(self) -> None:
        lost = self.fw.link_failures.mavlink_lost
        for i, ls in enumerate(self.links):
            ls.ep.signal_lost = i in lost

