"""The sim's end of PX4's simulator interface: HIL MAVLink, lockstep, pacing, time control.

Frame conversion happens in hilwire.py and only there: the plant speaks NED/FRD floats,
the wire speaks HIL_SENSOR / HIL_GPS / HIL_STATE_QUATERNION (MAVLink units).

Lockstep cycle k (one control period, default 4 ms):
  1. send [HIL_GPS if due][HIL_STATE_QUATERNION if due][BATTERY_STATUS if due][HIL_SENSOR(t_k)]
     as one write (GPS first, so the firmware has it before it steps on the IMU sample);
  2. wait for HIL_ACTUATOR_CONTROLS with time_usec == t_k (a stale or duplicate one is
     counted and ignored; after `RESEND_S` of silence the same bytes are re-sent);
  3. apply the controls and step the physics to t_{k+1};
  4. pace: never send t_{k+1} before wall0 + (t_{k+1} - t0) / speed (speed 0 = as fast as possible).
Before the first controls the sim waits for the firmware (as PX4's Gazebo plugin does) and
re-offers sample 0: vehicle time starts with the firmware, so a run is a function of its
inputs and seed, never of start-up timing. In real-time mode (no lockstep) the physics
freewheels at speed x wall clock with the latest controls.

Disturbances, time control (run, pause, step, speed) and snapshots arrive as COMMAND_LONG on
this link; commands.py serves them. A command that arrives while a cycle is in flight (sample
sent, controls not yet applied) waits for the end of that cycle: every command acts at a cycle
boundary, where the plant stands at t_k and no sample of t_k has gone out yet. So a pause
reports the time the vehicle stands at, a step of N periods moves it by exactly N, and a
disturbance applies at the same vehicle time whatever the pacing.

A firmware silent for `peer_timeout_s` (wall clock) ends the sim with exit status 3
and a message naming it: never a hang.
"""

from __future__ import annotations

import select
import sys
import time
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from fcuemu.iolib.fast import Decoder, Encoder
from fcuemu.iolib.spin import SpinGovernor
from fcuemu.iolib.argtypes import ArgumentTypeError, int_range
from fcuemu.iolib.transport import PtyDevice, Serial, UdpIn, parse_url
from fcuemu.iolib.wire import SIM_COMPID

from .commands import SimCommands
from .hilwire import (battery_fields, hil_gps_fields, hil_sensor_fields, hil_state_quaternion_fields,
                      obstacle_distance_fields)
from .snapshot import capture as capture_plant

RESEND_S = 0.1
# Busy-wait this long for the controls before blocking (iolib spin_readable): cheaper than being
# woken, and the fcu answers within a fraction of it.
SPIN_S = 0.001
KEEPALIVE_S = 0.25
EXIT_PEER_LOST = 3

_ARMED_FLAG = mavlink.MAV_MODE_FLAG_SAFETY_ARMED


class PeerLost(RuntimeError):
    pass


HIL_URL_FORMS = "udp:HOST:PORT, serial:DEVICE:BAUD or pty[:BAUD]"
HIL_DEFAULT_BAUD = 921600


class HilUrlError(ValueError):
    """A `--hil` URL that is not one of `HIL_URL_FORMS`: the message names the URL and its bad field."""


@dataclass(frozen=True)
class HilUrl:
    """A parsed HIL link URL: `kind` "udp" (`host`, `port`), "serial" (`device`, `baud`) or "pty" (`baud`)."""

    kind: str
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = HIL_DEFAULT_BAUD


def parse_hil_url(url: str) -> HilUrl:
    """`udp:HOST:PORT` / `udpin:HOST:PORT` (no HOST: 127.0.0.1), `serial:DEVICE[:BAUD]` (the device as
    `iolib.transport.parse_url` reads it), or `pty[:BAUD]`; `HilUrlError` otherwise."""
    scheme, _, rest = url.partition(":")
    if scheme in ("udp", "udpin"):
        host, _, port = rest.rpartition(":")
        return HilUrl("udp", host=host or "127.0.0.1", port=_url_int(url, "port", port, 0, 65535))
    if scheme == "serial":
        if not rest:
            raise HilUrlError(f"{url!r}: device missing (use {HIL_URL_FORMS})")
        _, device, baud = parse_url(url, default_baud=HIL_DEFAULT_BAUD)
        return HilUrl("serial", device=device, baud=baud)
    if scheme == "pty":
        return HilUrl("pty", baud=_url_int(url, "baud", rest, 1, 100_000_000) if rest else HIL_DEFAULT_BAUD)
    raise HilUrlError(f"{url!r}: use {HIL_URL_FORMS}")


def _url_int(url: str, field: str, text: str, lo: int, hi: int) -> int:
    try:
        return int_range(lo, hi)(text)
    except ArgumentTypeError as e:
        raise HilUrlError(f"{url!r}: {field} {e}") from None


def open_hil_transport(url: str):
    """The transport of a HIL URL (`parse_hil_url`): UDP bound here (port 0 = the kernel picks), a serial
    device, or a serial line offered here (a pseudo-terminal; the firmware opens its `device` as a serial port)."""
    hil = parse_hil_url(url)
    if hil.kind == "udp":
        return udp_server(hil.host, hil.port)
    if hil.kind == "serial":
        return Serial(hil.device, hil.baud)
    return PtyDevice(hil.baud)


def udp_server(host: str, port: int) -> UdpIn:
    """The sim's end of a UDP HIL link: bound here, talking to whoever (the fcu) sent last."""
    return UdpIn(host, port, single_peer=True)


class SimLink(SimCommands):
    """Runs the plant against the firmware over one HIL transport."""

    def __init__(self, plant, transport, *, sysid: int = 1, speed: float = 1.0, lockstep: bool = True,
                 control_period_us: int = 4000, peer_timeout_s: float = 1.0, connect_timeout_s: float = 30.0,
                 truth_rate_hz: float = 10.0, battery_rate_hz: float = 10.0, duration_s: float | None = None,
                 start_paused: bool = False, log=None, out=None, pair_token: int | None = None,
                 snapshot_dir: str | None = None):
        self.plant = plant
        self.pair_token = pair_token
        self.spin = SpinGovernor(SPIN_S)
        self.t = transport
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=SIM_COMPID)
        self.mav.robust_parsing = True
        # The hot pair on the fast path (iolib.fast); everything else through pymavlink.
        self._sensor_enc = Encoder(mavlink.MAVLink_hil_sensor_message, self.mav)
        self._controls_dec = Decoder(mavlink.MAVLink_hil_actuator_controls_message)
        self.speed = speed
        self.lockstep = lockstep
        self.period_us = control_period_us
        self.peer_timeout_s = peer_timeout_s
        self.connect_timeout_s = connect_timeout_s
        self.truth_every = max(1, int(round(1e6 / truth_rate_hz / control_period_us))) if truth_rate_hz > 0 else 0
        self.battery_every = max(1, int(round(1e6 / battery_rate_hz / control_period_us)))
        self.end_us = None if duration_s is None else plant.time_us + int(round(duration_s * 1e6))
        self.paused = start_paused
        self.steps_left = -1  # -1: run freely; n >= 0: n more periods, then pause
        self.pending_ack = None  # (command, target_system, target_component) to ack when paused
        self.log = log
        self.out = out or sys.stderr
        self.k = 0
        self.controls = (0.0, 0.0, 0.0, 0.0)
        self.armed = False
        self.last_rx_wall = time.monotonic()
        self.last_tx_wall = 0.0
        # strangers: datagrams from a firmware that was not ours (paired link), ignored
        self.stats = {"cycles": 0, "resends": 0, "stale_controls": 0, "bad_frames": 0, "strangers": 0}
        self.wall0 = None
        self.sim0_us = plant.time_us
        self.exit_reason = None
        self.snapshot_dir = snapshot_dir  # snapshot slots (commands.py)
        self.start_state = capture_plant(plant, 0)  # what SNAPSHOT_RESET goes back to
        self.mid_cycle = False  # a sample is out and its controls not yet applied
        self.deferred: list = []  # COMMAND_LONGs that came mid-cycle, served at its end

    # -- wire format --------------------------------------------------------
    def _pack_cycle(self) -> list:
        """This cycle's bytes, as the datagrams to send: GPS / truth / battery (when due) first,
        then HIL_SENSOR alone, so the firmware takes it on the fast path. A serial line gets
        them as one write."""
        p = self.plant
        mav = self.mav
        parts = []
        g = p.sample_gps()
        if g is not None:
            parts.append(mavlink.MAVLink_hil_gps_message(*hil_gps_fields(g)).pack(mav))
            mav.seq = (mav.seq + 1) & 0xFF
        if self.truth_every and self.k % self.truth_every == 0:
            parts.append(self._truth_msg().pack(mav))
            mav.seq = (mav.seq + 1) & 0xFF
        if self.k % self.battery_every == 0 and (b := p.battery_reading()) is not None:
            parts.append(mavlink.MAVLink_battery_status_message(*battery_fields(b)).pack(mav))
            mav.seq = (mav.seq + 1) & 0xFF
        if (rr := p.sample_ranges()) is not None:  # the range sensor (sim/world.py), as PX4 takes it
            parts.append(mavlink.MAVLink_obstacle_distance_message(
                *obstacle_distance_fields(rr, p.config.world.range_sensor)).pack(mav))
            mav.seq = (mav.seq + 1) & 0xFF
        sensor = self._sensor_enc.pack(*hil_sensor_fields(p.sample_sensors()))
        if not self.t.datagram:
            return [b"".join(parts) + sensor]
        return [b"".join(parts), sensor] if parts else [sensor]

    def _truth_msg(self):
        return mavlink.MAVLink_hil_state_quaternion_message(
            *hil_state_quaternion_fields(self.plant.truth(), self.plant.time_us))

    def _send_msg(self, msg) -> None:
        """Send one pymavlink message (pack() uses the sequence number; only send() would advance it)."""
        self._send(msg.pack(self.mav))
        self.mav.seq = (self.mav.seq + 1) & 0xFF

    def _heartbeat(self) -> None:
        self._send_msg(mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_GENERIC, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3))

    def _send(self, data: bytes) -> None:
        self.t.send(data)
        self.last_tx_wall = time.monotonic()

    def _send_cycle(self, datagrams: list) -> None:
        for d in datagrams:
            self.t.send(d)
        self.last_tx_wall = time.monotonic()

    # -- receive ------------------------------------------------------------
    def _receive(self, wait_s: float) -> bool:
        """Wait up to wait_s for input, handle it; True if controls answering the current sample came."""
        if wait_s > 0:
            r, _, _ = select.select([self.t], [], [], wait_s)
            if not r:
                return False
        if self.t.datagram:
            chunks = self.t.recv_datagrams()
        else:
            data = self.t.recv()
            chunks = [data] if data else []
        if not chunks:
            return False
        self.last_rx_wall = time.monotonic()
        got = False
        for data in chunks:
            got |= self._handle(data)
        return got

    def _handle(self, data: bytes) -> bool:
        """One datagram (or stream chunk); True if it held the controls answering the current sample."""
        mav = self.mav
        if mav.buf_len() == 0:  # a datagram, or a read of the line holding just the controls
            f = self._controls_dec.fields(data)  # time_usec, controls, mode, flags
            if f is not None:
                return self._controls(f[0], f[1], f[2])
        try:
            msgs = mav.parse_buffer(data) or []
        except mavlink.MAVError:
            self.stats["bad_frames"] += 1
            return False
        got = False
        for m in msgs:
            mid = m.get_msgId()
            if mid == mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS:
                got |= self._controls(m.time_usec, m.controls, m.mode)
            elif mid == mavlink.MAVLINK_MSG_ID_COMMAND_LONG:
                if self.mid_cycle:
                    self.deferred.append(m)
                else:
                    self._command(m)
            elif mid == mavlink.MAVLINK_MSG_ID_BAD_DATA:
                self.stats["bad_frames"] += 1
        return got

    def _await(self, wait_s: float) -> bool:
        """Wait up to wait_s for the controls answering the current sample.

        On UDP this blocks in one recv with a kernel timeout per datagram (no select, no
        draining reads): at 250 Hz x 50 the system calls are a large share of a cycle."""
        if not self.t.datagram:
            # A serial line as fast as it goes (the fcu on our pty): its answer comes within the
            # fcu's step, as on UDP. A paced line (the vserial pump) takes its baud-rate time.
            if self.speed == 0 and (spin := self.spin.check(time.perf_counter())):
                self.t.spin_readable(spin)
            return self._receive(wait_s)
        spin = self.spin.check(time.perf_counter())
        if spin:
            self.t.spin_readable(spin)  # the answer usually comes within the fcu's step
        deadline = None
        while True:
            data = self.t.recv_wait(wait_s)
            if data is None:
                return False
            self.last_rx_wall = now = time.monotonic()
            if self._handle(data):
                return True
            if deadline is None:
                deadline = now + wait_s
            wait_s = deadline - now
            if wait_s <= 0:
                return False

    def _controls(self, time_usec: int, c, mode: int) -> bool:
        """Apply HIL_ACTUATOR_CONTROLS if it answers the current sample (always in real-time mode)."""
        if time_usec == self.plant.time_us or not self.lockstep:
            self.controls = (c[0], c[1], c[2], c[3])
            self.armed = bool(mode & _ARMED_FLAG)
            return True
        self.stats["stale_controls"] += 1
        return False

    def _restart_pacing(self) -> None:
        self.wall0 = time.monotonic()
        self.sim0_us = self.plant.time_us

    def _check_peer(self, what: str) -> None:
        silent = time.monotonic() - self.last_rx_wall
        if silent > self.peer_timeout_s:
            raise PeerLost(f"firmware (fcu) silent for {silent:.1f} s ({what}, vehicle time "
                           f"{self.plant.time_us / 1e6:.3f} s)")

    # -- main loop ----------------------------------------------------------
    def wait_for_firmware(self) -> None:
        """Block until the fcu speaks on the link (it sends HEARTBEAT first, as PX4 does).

        Paired (`pair_token`, set by the launcher over UDP): only a firmware whose HEARTBEAT
        carries the token in custom_mode is adopted. Without it, an fcu whose own sim died would
        be adopted by the next sim that binds the freed port (instance "auto"), and keep both
        vehicles from noticing anything."""
        deadline = time.monotonic() + self.connect_timeout_s
        vet = self.pair_token is not None and hasattr(self.t, "recv_unadopted")
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise PeerLost(f"no firmware connected on {self.t.description} within {self.connect_timeout_s:.0f} s")
            r, _, _ = select.select([self.t], [], [], min(remaining, 0.5))
            if not r:
                continue
            if not vet:
                if self.t.recv():
                    self.last_rx_wall = time.monotonic()
                    return
                continue
            while (item := self.t.recv_unadopted()) is not None:
                data, addr = item
                if self._carries_token(data):
                    self.t.adopt(addr)
                    self.last_rx_wall = time.monotonic()
                    return
                self.stats["strangers"] += 1

    def _carries_token(self, data: bytes) -> bool:
        probe = mavlink.MAVLink(None)
        probe.robust_parsing = True
        try:
            msgs = probe.parse_buffer(data) or []
        except mavlink.MAVError:
            return False
        return any(m.get_msgId() == mavlink.MAVLINK_MSG_ID_HEARTBEAT and m.custom_mode == self.pair_token
                   for m in msgs)

    def run(self) -> int:
        """Run until the duration ends, the firmware goes silent, or a signal stops us."""
        try:
            self.wait_for_firmware()
            self._loop()
        except PeerLost as e:
            self.exit_reason = str(e)
            print(f"sim: {e}; exiting", file=self.out, flush=True)
            return EXIT_PEER_LOST
        finally:
            if self.log is not None:
                self.log.close()
        self.exit_reason = "duration reached"
        return 0

    def _loop(self) -> None:
        plant = self.plant
        period = self.period_us
        lockstep = self.lockstep
        log = self.log
        self._restart_pacing()
        cycle_bytes = None
        first = True
        while True:
            if self.end_us is not None and plant.time_us >= self.end_us:
                return
            # Paused: keep the link alive and serve commands.
            while self.paused:
                if time.monotonic() - self.last_tx_wall >= KEEPALIVE_S:
                    self._heartbeat()
                self._receive(KEEPALIVE_S)
                self._check_peer("paused")
            # Pace against the wall clock.
            if self.speed > 0:
                target = self.wall0 + (plant.time_us - self.sim0_us) / 1e6 / self.speed
                delay = target - time.monotonic()
                if delay > 0:
                    # Serve commands while waiting, so pause/step answer promptly at slow speeds.
                    self._receive(delay)
                    if self.paused:
                        continue
            if cycle_bytes is None:
                cycle_bytes = self._pack_cycle()
            self.mid_cycle = True
            self._send_cycle(cycle_bytes)
            # Lockstep: wait for the controls answering this sample.
            if lockstep:
                sent = time.monotonic()
                if first:
                    sent_first = sent
                while not self._await(KEEPALIVE_S if first else RESEND_S):
                    now = time.monotonic()
                    if first:
                        if now - sent_first > self.connect_timeout_s:
                            raise PeerLost("firmware connected but never answered a sensor sample "
                                           f"within {self.connect_timeout_s:.0f} s")
                    else:
                        self._check_peer("waiting for HIL_ACTUATOR_CONTROLS")
                    if now - sent >= RESEND_S:
                        self._send_cycle(cycle_bytes)
                        self.stats["resends"] += 1
                        sent = now
            else:
                # Real time: freewheel with the latest controls; the firmware must keep talking
                # once it has started.
                if self._receive(0):
                    first = False
                if not first:
                    self._check_peer("real-time mode")
            first = False if lockstep else first
            cycle_bytes = None
            if self.armed:
                plant.set_actuators(self.controls, True)
            else:
                plant.set_actuators((0.0, 0.0, 0.0, 0.0), False)
            plant.step(period)
            self.k += 1
            self.stats["cycles"] += 1
            if log is not None:
                log.write((plant.time_us, *plant.x, 1.0 if plant.on_ground else 0.0,
                           *self.controls, 1.0 if self.armed else 0.0, 1.0 if plant.collision else 0.0,
                           plant.clearance_m))
            for _, severity, text in plant.take_world_events():  # the fcu relays them to its clients
                self._send_msg(mavlink.MAVLink_statustext_message(severity, text.encode()[:50]))
            self.mid_cycle = False
            if self.steps_left > 0:
                self.steps_left -= 1
                if self.steps_left == 0:
                    self._finish_steps()
            if self.deferred:
                commands, self.deferred = self.deferred, []
                for m in commands:
                    self._command(m)

    def summary(self) -> dict:
        return {"sim_time_s": (self.plant.time_us) / 1e6, **self.stats, "spin_backoffs": self.spin.backoffs,
                "exit": self.exit_reason}
