"""The fcu process: the firmware core under a thin shell of MAVLink links and a clock.

Lockstep (default): the firmware's clock is HIL_SENSOR.time_usec; each new sample
runs one scheduler tick, and the tick's `hil_out` task answers with
HIL_ACTUATOR_CONTROLS before the telemetry and logging tasks run (so the sim
steps while we do the rest). A repeated sample (the sim re-offers it when an
answer got lost) is answered again from cache without running the tick twice.
Real-time (`--realtime`): a monotonic-deadline loop at 250 Hz (sleep, then spin
the last ~0.3 ms) runs the tick on the latest sample, under SCHED_FIFO where the
system allows it (`--rt-priority`, as PX4 on Linux; the summary says which).

The sim may start before or after us: until its first datagram the fcu greets it with a
HEARTBEAT every 20 ms (for up to `--hil-connect-timeout` s), and a client's commands for the
sim (time control, disturbances, snapshots) wait until it has answered. Once connected, if the sim
goes silent for `--peer-timeout` wall seconds the fcu fails safe: it cuts the motors,
tells every client (STATUSTEXT, severity CRITICAL) and exits with status 3. Either
timeout exits with status 3. SIGTERM / Ctrl-C end it cleanly with a summary.
"""

from __future__ import annotations

import json
import os
import select
import signal
import sys
import time

from fcuemu.iolib.args import parse_assignments
from fcuemu.iolib.argtypes import quiet_stdout
from fcuemu.iolib.snapshot import default_snapshot_dir, ensure_snapshot_dir
from fcuemu.iolib.fast import Decoder, Encoder
from fcuemu.iolib.spin import SpinGovernor
from fcuemu.iolib.tlog import TlogWriter
from fcuemu.iolib.transport import TransportError
from fcuemu.iolib.wire import API_BASE_PORT, GCS_PORT, HIL_BASE_PORT, SIM_COMMANDS, SNAPSHOT_CMD

from .core import Firmware
from .mavlink.dialect import mavlink
from .mavlink.endpoint import Endpoint
from .mavlink.hil import battery_from_hil, gps_from_hil, obstacle_from_hil, sensor_from_fields, sensor_from_hil
from .mavlink.linkspec import LinkConfig
from .mavlink.snapshots import SnapshotService
from .mavlink.vehicle import VehicleInterface
from .params import ParamError, ParamRegistry
from .scheduler import Scheduler
from .snapshot import started
from .storage import StateDir
from .tasks import CONTROL_HZ, add_tasks

EXIT_PEER_LOST = 3
HOUSEKEEPING_S = 0.25
# Until the simulator first answers, greet it this often (it may start after us; it gives up
# after --hil-connect-timeout); from its first datagram on, --peer-timeout applies.
HIL_HELLO_S = 0.02
# Lockstep: when the next sample came sooner than this after our controls (a free-running sim),
# busy-wait up to this long for it before blocking; at speed 1 the sim's pacing makes the gap
# ~4 ms and we block at once. A process that is running when its datagram comes needs no
# wake-up, the dearest part of a cycle here (BENCHMARKS.md).
LOCKSTEP_SPIN_S = 0.001
SPIN_S = 0.0003
_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
_CUSTOM = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


class _Stop(Exception):
    pass


def _raise_stop(*_):
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # once: a second SIGTERM must not cut the summary short
    raise _Stop()


def emit(event: dict) -> None:
    """A status line for the launcher; one that went away first (a closed pipe) is no error of ours."""
    try:
        sys.stdout.write("@fcuemu " + json.dumps(event) + "\n")
        sys.stdout.flush()
    except (BrokenPipeError, ValueError):
        quiet_stdout()


class JitterStats:
    """Real-time mode: how late each tick started against its deadline (1 us histogram bins)."""

    def __init__(self):
        self.hist = [0] * 10001
        self.n = 0
        self.max_s = 0.0
        self.missed = 0

    def add(self, late_s: float) -> None:
        us = int(late_s * 1e6)
        self.hist[us if 0 <= us < 10000 else (0 if us < 0 else 10000)] += 1
        self.n += 1
        if late_s > self.max_s:
            self.max_s = late_s

    def percentile_us(self, p: float) -> int:
        target, seen = p / 100.0 * self.n, 0
        for us, c in enumerate(self.hist):
            seen += c
            if seen >= target:
                return us
        return 10000

    def summary(self) -> dict:
        return {"ticks": self.n, "p50_us": self.percentile_us(50), "p99_us": self.percentile_us(99),
                "max_us": round(self.max_s * 1e6, 1), "missed_periods": self.missed}


class FcuProcess:
    def __init__(self, args):
        self.args = args
        self.sysid = args.sysid if args.sysid is not None else 1 + args.instance
        self.state = None
        if getattr(args, "state_dir", None):
            self.state = StateDir(args.state_dir).create()
            if not args.params:
                args.params = self.state.params_file
            if not getattr(args, "signing_file", None):
                args.signing_file = self.state.signing_file
        self.params = self._load_params(args)
        self.t_us = 0
        self.utc_start_us = int(args.utc_start * 1e6)
        self.log_dir = args.log_dir
        self.tlog = None
        if self.log_dir:
            os.makedirs(self.log_dir, exist_ok=True)
            # Vehicle time (plus the fixed --utc-start): a lockstep run's log does not depend on the wall clock.
            self.tlog = TlogWriter(os.path.join(self.log_dir, "fcu.tlog"), self._utc_us, on_error=self._log_failed)
        self.fw = Firmware(self.params, use_truth=args.truth)
        # Links.
        hil_url = args.hil or f"udpout:127.0.0.1:{HIL_BASE_PORT + args.instance}"
        # Point to point: only the simulator's datagrams count as HIL data (peer-loss detection).
        self.hil = Endpoint.open("hil", hil_url, self.sysid, 1, self.tlog, single_peer=True)
        # The hot pair on the fast path (iolib.fast, byte-identical to pymavlink); the rest via pymavlink.
        self._sensor_dec = Decoder(mavlink.MAVLink_hil_sensor_message)
        self._controls_enc = Encoder(mavlink.MAVLink_hil_actuator_controls_message, self.hil.mav)

        links = []
        if not args.no_api_link:
            links.append(Endpoint.open("api", f"udpout:127.0.0.1:{API_BASE_PORT + args.instance}", self.sysid, 1, self.tlog))
        if not args.no_gcs_link:
            links.append(Endpoint.open("gcs", args.gcs_url or f"udpout:127.0.0.1:{GCS_PORT}", self.sysid, 1, self.tlog))
        for i, url in enumerate(args.mavlink):
            links.append(Endpoint.open(f"extra{i}", url, self.sysid, 1, self.tlog))
        self.links = links
        self.vehicle = VehicleInterface(self.fw, links, sysid=self.sysid, airframe=args.airframe_name,
                                        forward_to_sim=self._forward_to_sim, clock_utc_us=self._utc_us,
                                        onboard_links={"api"}, link_config=LinkConfig.from_args(args),
                                        state=self.state)
        self.steplog = None
        if self.log_dir:
            from fcuemu.iolib.steplog import StepLog

            self.steplog = StepLog(os.path.join(self.log_dir, "fcu_steps.bin"), self.fw.LOG_COLUMNS,
                                   {"sysid": self.sysid, "airframe": args.airframe_name}, on_error=self._log_failed)
        # The schedule: the task table's core tasks (the firmware) and shell tasks (this process).
        self.sched = Scheduler(CONTROL_HZ)
        functions = {**self.fw.tasks(), **self.vehicle.tasks(), "hil_out": self._task_hil_out}
        if self.steplog is not None:
            functions["log"] = self._task_log
        add_tasks(self.sched, functions)
        self.vehicle.sched = self.sched
        self.last_sensor_t = -1
        self.last_controls_bytes = None
        self.last_hil_rx = None  # wall time of the simulator's last datagram; None: not heard yet
        self._to_sim_waiting: list = []  # simulator commands from clients before the sim answered
        self._controls_sent = 0.0  # perf_counter when our last controls left
        self.sample_gap_s = 1.0  # from our controls to the sim's next sample (lockstep spin or block)
        self.started_wall = time.monotonic()
        self.stats = {"samples": 0, "duplicates": 0, "backwards": 0}
        self._pending_sim_acks: list = []
        self.snapshots = self.vehicle.snapshots = SnapshotService(
            self.fw, self.sched, self.vehicle, forward_to_sim=self._forward_to_sim, lockstep=not args.realtime,
            snapshot_dir=ensure_snapshot_dir(args.snapshot_dir or default_snapshot_dir(self.sysid)), on_restored=self._on_restored)

    # -- set-up -------------------------------------------------------------
    @staticmethod
    def _load_params(args) -> ParamRegistry:
        from .params.registry import read_param_file

        params = ParamRegistry()
        if args.defaults:  # every entry checked first: a bad file is refused whole, naming the entry
            params.set_defaults(read_param_file(args.defaults, params.defs, "defaults file"))
        if args.params:
            params.bind_file(args.params)  # strict too (ParamError names the file and the entry)
        try:
            assignments = parse_assignments(args.set, "--set")
        except ValueError as e:
            raise ParamError(str(e)) from None
        for name, value in assignments.items():
            params.set(name, value)
        return params

    def _utc_us(self) -> int:
        return self.utc_start_us + self.t_us

    def _log_failed(self, text: str) -> None:
        """A log that cannot be written (a full disk) stops; the vehicle flies on and says so."""
        print(f"fcu: log {text}", file=sys.stderr, flush=True)
        vehicle = getattr(self, "vehicle", None)
        if vehicle is not None:
            vehicle.statustext(2, f"log {os.path.basename(text.split(':', 1)[0])} stopped: disk write failed")

    # -- HIL ----------------------------------------------------------------
    def _on_sample(self, sample) -> None:
        """A new HIL_SENSOR: one scheduler tick in lockstep (a repeat is answered from cache)."""
        t = sample.time_us
        if t == self.last_sensor_t and self.last_controls_bytes is not None:
            self.stats["duplicates"] += 1
            self.fw.drop_pending()  # the GPS / battery the sim re-sent with it were applied already
            self.hil.send_bytes(self.last_controls_bytes)
            return
        if t < self.last_sensor_t:
            self.stats["backwards"] += 1
            return
        self.last_sensor_t = t
        self.stats["samples"] += 1
        now = time.perf_counter()
        self.sample_gap_s = now - self._controls_sent
        self.fw.on_sensor(sample)
        if not self.args.realtime:
            self.t_us = t
            self.sched.run(t)

    def _service_hil(self) -> None:
        ep = self.hil
        t = ep.transport
        if not t.datagram:  # a serial line: a byte stream
            data = t.recv()
            if data:
                self._heard_sim()
                ep.stats.rx_bytes += len(data)
                # The sim writes a cycle's frames at once, the sensor sample last: when the read
                # ends with it, the sample takes the fast path and the rest goes to pymavlink.
                split = self._sensor_dec.split_last(data) if ep.mav.buf_len() == 0 else None
                msgs = ep.parse(split[0] if split is not None else data)
                if msgs:
                    self._on_hil(msgs)
                if split is not None:
                    ep.stats.rx_msgs += 1
                    if self.tlog is not None:
                        self.tlog(data[len(split[0]):])
                    self._on_sample(sensor_from_fields(split[1]))
            return
        # UDP: datagram by datagram; the sensor sample ends a cycle's input (GPS / battery / truth
        # come before it), so stop reading there rather than pay for a read that finds nothing.
        got = False
        while True:
            data = t.recv_nowait()
            if data is None:
                break
            got = True
            ep.stats.rx_bytes += len(data)
            if ep.mav.buf_len() == 0:
                f = self._sensor_dec.fields(data)
                if f is not None:
                    ep.stats.rx_msgs += 1
                    if self.tlog is not None:
                        self.tlog(data)
                    self._on_sample(sensor_from_fields(f))
                    break
            msgs = ep.parse(data)
            if msgs:
                self._on_hil(msgs)
        if got:
            self._heard_sim()

    def _on_hil(self, msgs) -> None:
        fw = self.fw
        for m in msgs:
            mid = m.get_msgId()
            if mid == mavlink.MAVLINK_MSG_ID_HIL_SENSOR:
                self._on_sample(sensor_from_hil(m))
            elif mid == mavlink.MAVLINK_MSG_ID_HIL_GPS:
                fw.on_gps(gps_from_hil(m))
            elif mid == mavlink.MAVLINK_MSG_ID_HIL_STATE_QUATERNION:
                fw.on_truth(m)
                self.vehicle.on_truth(m)
            elif mid == mavlink.MAVLINK_MSG_ID_BATTERY_STATUS:
                fw.on_battery(battery_from_hil(m))
            elif mid == mavlink.MAVLINK_MSG_ID_OBSTACLE_DISTANCE:
                fw.on_obstacle_distance(obstacle_from_hil(m))
            elif mid == mavlink.MAVLINK_MSG_ID_COMMAND_ACK:
                if m.command in SIM_COMMANDS:
                    self.vehicle.on_sim_ack(m)
                elif m.command == SNAPSHOT_CMD:
                    self.snapshots.on_sim_ack(m)
            elif mid == mavlink.MAVLINK_MSG_ID_STATUSTEXT:  # the sim's word (why it refused a snapshot)
                self.vehicle.links.broadcast(m)

    def _on_restored(self, t_us: int) -> None:
        """A snapshot was restored (the sim stands at t_us): the shell's lockstep fields follow the core."""
        self.last_sensor_t = self.fw.time_us if started(self.sched) else -1
        self.last_controls_bytes = None
        self.t_us = self.fw.time_us
        if self.steplog is not None:
            self.steplog.cut(t_us - 1)

    def _forward_to_sim(self, msg) -> None:
        """A client's simulator command (time control, disturbances, snapshots) on to the sim.

        Until the sim has answered our hello it has not adopted us, and drops what we send as a
        stranger's (sim/link.py `wait_for_firmware`): such a command waits here until it has."""
        if self.last_hil_rx is None:
            self._to_sim_waiting.append(msg)
            return
        self.hil.send(msg)

    def _heard_sim(self) -> None:
        """The sim said something; the first time, send it the commands that waited for it."""
        first = self.last_hil_rx is None
        self.last_hil_rx = time.monotonic()
        if first:
            waiting, self._to_sim_waiting = self._to_sim_waiting, []
            for msg in waiting:
                self.hil.send(msg)

    def _task_hil_out(self, t_us: int) -> None:
        out = self.fw.bus.actuator_outputs
        c = out.controls
        controls = [c[0], c[1], c[2], c[3], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        mode = (_ARMED | _CUSTOM) if out.armed else _CUSTOM
        buf = self._controls_enc.pack(self.last_sensor_t, controls, mode, 1)
        self.last_controls_bytes = buf
        self.hil.send_bytes(buf)
        self._controls_sent = time.perf_counter()
        if self.tlog is not None:
            self.tlog(buf)

    def _task_log(self, t_us: int) -> None:
        self.steplog.write(self.fw.log_row())

    # -- loops --------------------------------------------------------------
    def _hil_heartbeat(self) -> None:
        self.hil.send(mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, self.args.pair_token, mavlink.MAV_STATE_ACTIVE, 3))

    def _fail_safe_peer_lost(self, text: str) -> int:
        print(f"fcu: {text}; exiting", file=sys.stderr, flush=True)
        self.fw.fail_safe_cut(text)
        self.vehicle.flush_events()
        self.vehicle.send_heartbeats()
        return EXIT_PEER_LOST

    def run(self) -> int:
        poller = select.poll()
        by_fd = {}
        for ep in [self.hil] + self.links:
            poller.register(ep.fileno(), select.POLLIN)
            by_fd[ep.fileno()] = ep
        wall0 = time.monotonic()
        rc = 0
        signal.signal(signal.SIGTERM, _raise_stop)
        try:  # from the ready line on, a stop ends with the summary
            self._hil_heartbeat()
            self.vehicle.send_heartbeats()  # clients see the vehicle at once, before the sim connects
            emit({"event": "ready", "process": "fcu", "sysid": self.sysid, "pid": os.getpid(),
                  "hil": self.hil.transport.description, "hil_port": self.hil.port,
                  "links": {ep.name: {"url": ep.transport.description, "port": ep.port} for ep in self.links}})
            if self.args.realtime:
                rc = self._loop_realtime(poller, by_fd)
            else:
                rc = self._loop_lockstep(poller, by_fd)
        except (_Stop, KeyboardInterrupt):
            rc = 0
        finally:
            wall = time.monotonic() - wall0
            self.close()
            summary = {"event": "summary", "process": "fcu", "rc": rc, "sim_time_s": self.t_us / 1e6,
                       "wall_time_s": round(wall, 3), "rtf": round(self.t_us / 1e6 / wall, 2) if wall > 0 else 0.0,
                       "tasks": self.sched.report(), **self.stats,
                       "links": {ep.name: {"rx_bytes": ep.stats.rx_bytes, "rx_msgs": ep.stats.rx_msgs,
                                           "rx_bad": ep.stats.rx_bad, "rx_bad_bytes": ep.stats.rx_bad_bytes,
                                           "rx_rejected": ep.stats.rx_rejected}
                                 for ep in [self.hil] + self.links}}
            if getattr(self, "spin", None) is not None:
                summary["spin_backoffs"] = self.spin.backoffs
            if getattr(self, "jitter", None) is not None:
                summary["period_jitter"] = {**self.jitter.summary(), "scheduling": self.scheduling}
            emit(summary)
        return rc

    def _service(self, events, by_fd) -> None:
        for fd, _ in events:
            ep = by_fd.get(fd)
            if ep is None:
                continue
            if ep is self.hil:
                self._service_hil()
                continue
            msgs = ep.poll()
            if msgs:
                self.vehicle.handle(ep, msgs)

    def _housekeeping(self) -> int | None:
        now = time.monotonic()
        if self.last_hil_rx is None:
            if now - self.started_wall > self.args.hil_connect_timeout:
                return self._fail_safe_peer_lost(f"no simulator answered on {self.hil.transport.description} "
                                                 f"within {self.args.hil_connect_timeout:g} s")
        elif now - self.last_hil_rx > self.args.peer_timeout:
            return self._fail_safe_peer_lost(f"simulator lost: no HIL data for {now - self.last_hil_rx:.1f} s; "
                                             f"motors off")
        self._hil_heartbeat()
        self.vehicle.wall_tick(now)
        return None

    def _loop_lockstep(self, poller, by_fd) -> int:
        next_house = time.monotonic() + HIL_HELLO_S
        hil = self.hil.transport
        gov = SpinGovernor(LOCKSTEP_SPIN_S)  # UDP or a serial line: spins only while samples come quickly
        self.spin = gov
        while True:
            if (self.sample_gap_s < LOCKSTEP_SPIN_S and (spin := gov.check(time.perf_counter()))
                    and hil.spin_readable(spin)):
                self._service_hil()
                timeout_ms = 0  # the other links: only what is there, then back to the sim
            else:
                timeout_ms = max(0, int((next_house - time.monotonic()) * 1000) + 1)
            events = poller.poll(timeout_ms)
            if events:
                self._service(events, by_fd)
            if time.monotonic() >= next_house:
                rc = self._housekeeping()
                if rc is not None:
                    return rc
                next_house = time.monotonic() + (HOUSEKEEPING_S if self.last_hil_rx is not None else HIL_HELLO_S)

    def _loop_realtime(self, poller, by_fd) -> int:
        period = self.sched.tick_period_us / 1e6
        t0 = time.monotonic()
        next_tick = t0 + period
        next_house = t0 + HIL_HELLO_S
        k = 0
        self.jitter = JitterStats()
        self.scheduling = _realtime_scheduling(self.args.rt_priority)
        while True:
            now = time.monotonic()
            wait = next_tick - now - SPIN_S
            if wait > 0:
                if wait >= 0.001:
                    events = poller.poll(int(wait * 1000))  # whole milliseconds, links serviced meanwhile
                else:
                    time.sleep(wait)  # the sub-millisecond rest: asleep, not polling in a loop
                    events = poller.poll(0)
                if events:
                    self._service(events, by_fd)
                continue
            while time.monotonic() < next_tick:  # spin the last fraction of a millisecond
                pass
            self.jitter.add(time.monotonic() - next_tick)
            k += 1
            self.t_us = k * self.sched.tick_period_us
            self.sched.run(self.t_us)
            next_tick += period
            late = time.monotonic() - next_tick
            if late > 0:  # skip whole periods we can no longer make
                skipped = int(late / period) + 1
                self.jitter.missed += skipped
                next_tick += skipped * period
            events = poller.poll(0)
            if events:
                self._service(events, by_fd)
            if time.monotonic() >= next_house:
                rc = self._housekeeping()
                if rc is not None:
                    return rc
                next_house = time.monotonic() + (HOUSEKEEPING_S if self.last_hil_rx is not None else HIL_HELLO_S)

    def close(self) -> None:
        self.vehicle.close()
        if self.steplog is not None:
            self.steplog.close()
        if self.tlog is not None:
            self.tlog.close()


def _realtime_scheduling(priority: int) -> str:
    """Real-time mode: ask for SCHED_FIFO, as PX4 does for its tasks on Linux, so that other
    processes (and the sim) cannot delay a tick; without the privilege, stay SCHED_OTHER. The loop
    sleeps all but the last ~0.3 ms of each period, and the kernel's RT throttling keeps the rest
    of the machine alive whatever happens."""
    if priority <= 0:
        return "SCHED_OTHER"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        return f"SCHED_FIFO {priority}"
    except (AttributeError, OSError) as e:
        return f"SCHED_OTHER (SCHED_FIFO refused: {getattr(e, 'strerror', None) or e})"


def run(args) -> int:
    try:
        proc = FcuProcess(args)
    except (ParamError, TransportError, OSError, ValueError) as e:
        print(f"fcu: {e}", file=sys.stderr)
        return 2
    return proc.run()
