"""The vehicle side of MAVLink: what mavsdk, QGroundControl and `gcs` talk to.

One VehicleInterface serves every GCS/API link: it streams telemetry at each
link's rates (vehicle time), answers commands, parameters, missions, offboard and
manual input, turns firmware events into STATUSTEXT, and relays time-control
commands to the sim. Messages addressed to another system (or another
component of ours) are ignored, as a router would.

Per link, as PX4's MAVLink module: a telemetry budget (`datarate`, bytes/s: the link
spec's, else half of a serial or emulated line's baud / 10) scales the streams down when
their estimated bandwidth exceeds it, and RADIO_STATUS from a telemetry radio on the link
(a real SiK, or the emulator's) scales them further while the radio's transmit buffer
runs low (txbuf < 25 %: x0.8, < 35 %: x0.975, > 50 %: x1.025 per report, 1..100 %); the
product, 5..100 %, stretches every stream's interval except HEARTBEAT's. A link whose
spec asks for emulation runs through a LinkEmulator (linkemu.py), advanced every tick by
the `link_emu` task; MAVLink 2 signing (signing.py) is applied to every link here.
"""

from __future__ import annotations

import sys
import time

from fcuemu.iolib.wire import SIM_COMMANDS, SIM_CONTROL_CMD, SIM_STEP

from ..commander.result import ACCEPTED, IN_PROGRESS, UNSUPPORTED, DENIED, CommandResult
from ..topics import ManualControl
from . import commands
from .dialect import mavlink as m
from .emulated import EmulatedTransport
from .linkemu import LinkEmulator
from .linkspec import LinkConfig, link_spec_for
from .mission import MissionServer
from .offboard import OffboardHandler
from .params import ParamServer
from .signing import VehicleSigning
from .streams import CONST_RATE, FRAME_BYTES, MSG_IDS, NAMES_BY_ID, NORMAL_RATES, ONBOARD_RATES, SIGNATURE_BYTES, STREAMS

WALL_HEARTBEAT_S = 1.0
_UNBUILT = object()
BAD_FRAME_REPORT_S = 5.0  # at most one "malformed frames" STATUSTEXT per link per this many wall seconds
RETRANSMIT_MEMORY_S = 3.0
FLIGHT_SW_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | 255  # reported as PX4 v1.15.0 release
# PX4 mavlink_main.cpp: RADIO_BUFFER_CRITICAL_LOW / LOW / HALF percentages, multiplier limits.
RADIO_CRITICAL_PCT, RADIO_LOW_PCT, RADIO_HALF_PCT = 25, 35, 50
RADIO_MULT_MIN, RATE_MULT_MIN = 0.01, 0.05
RADIO_TIMEOUT_US = 5_000_000  # PX4 MAV_RADIO_TOUT: without RADIO_STATUS for this long, the radio is gone


class LinkState:
    """Per-link stream table: message name -> interval (us, vehicle time) and next due time."""

    def __init__(self, ep, rates: dict):
        self.ep = ep
        self.default_rates = rates
        self.interval_us = {name: int(1e6 / hz) for name, hz in rates.items() if hz > 0}
        self.next_us = {name: 0 for name in self.interval_us}
        self.last_heartbeat_wall = 0.0
        self.reported_bad = 0
        self.next_any_us = 0  # earliest next_us over all streams (skip the link until then)
        self.bad_report_wall = -BAD_FRAME_REPORT_S
        # Rate control (PX4 Mavlink::update_rate_mult): intervals actually used, stretched by rate_mult.
        self.send_interval_us = dict(self.interval_us)
        self.datarate = None  # bytes/s budget for the streams, None = unlimited
        self.rate_mult = 1.0
        self.radio_mult = 1.0
        self.radio_seen_us = None  # vehicle time of the last RADIO_STATUS on this link
        self.radio = None  # the last RADIO_STATUS
        self.emu = None  # EmulatedTransport when the link is emulated
        self.spec = None


class VehicleInterface:
    def __init__(self, fw, links, *, sysid: int, airframe: str = "", forward_to_sim=None,
                 clock_utc_us=None, onboard_links=("api",), link_config: LinkConfig | None = None):
        self.fw = fw
        self.sysid = sysid
        self.airframe = airframe
        self.links = [LinkState(ep, ONBOARD_RATES if ep.name in onboard_links else NORMAL_RATES) for ep in links]
        self._by_ep = {ls.ep: ls for ls in self.links}
        cfg = link_config or LinkConfig()
        self.signing = VehicleSigning(cfg.signing_file, cfg.signing_key)
        self._emulated = []
        for i, ls in enumerate(self.links):
            self._setup_link(ls, i, cfg)
        self._forward_to_sim = forward_to_sim
        self._clock_utc_us = clock_utc_us or (lambda: 0)
        self.params = ParamServer(fw.params, self.statustext)
        self.params.broadcast = self.broadcast
        self.missions = MissionServer(fw.mission, self.statustext, lambda: STREAMS["MISSION_CURRENT"].build(self))
        self.offboard = OffboardHandler(fw, self.statustext)
        self.truth = None
        self._sim_requests: list = []  # (endpoint, (sysid, compid), command) awaiting the sim's ack
        self._recent: dict = {}  # (src, command) -> (wall time, CommandResult)
        self._home_version = -1
        self._mission_state = None
        self.sched = None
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
            "RADIO_STATUS": self._on_radio_status,
            "SETUP_SIGNING": self._on_setup_signing,
        }
        for name in MissionServer.MESSAGES:
            self.handlers[name] = self._on_mission
        for name in OffboardHandler.MESSAGES:
            self.handlers[name] = self.offboard.handle

    # -- links: emulation, rate control, signing -----------------------------------
    def _setup_link(self, ls: LinkState, index: int, cfg: LinkConfig) -> None:
        ep = ls.ep
        spec = ls.spec = link_spec_for(ep, cfg)
        transport = ep.transport
        trusted = getattr(transport, "kind", "") == "serial"
        if spec is not None and spec.trusted is not None:
            trusted = spec.trusted
        if spec is not None and spec.emulated:
            emu = LinkEmulator(ep.name, spec, cfg.seed, lambda fw=self.fw: fw.time_us)
            ep.transport = ls.emu = EmulatedTransport(transport, emu)
            ep.datagram = True  # the emulator hands over whole frames
            self._emulated.append(ls)
        self.signing.attach(ep, index, trusted, spec.signing if spec is not None else True)
        self._link_budget(ls)

    def _link_budget(self, ls: LinkState) -> None:
        spec = ls.spec
        baud = None
        if spec is not None and spec.emulated and spec.baud:
            baud = spec.baud
        elif getattr(ls.ep.transport, "kind", "") == "serial":
            baud = getattr(ls.ep.transport, "baud", None)
        if spec is not None and spec.datarate:
            ls.datarate = spec.datarate
        else:
            ls.datarate = baud / 20.0 if baud else None  # PX4 MAV_x_RATE 0: half the line
        self._update_rates(ls)

    def _update_rates(self, ls: LinkState) -> None:
        """PX4's rate multiplier: min(bandwidth share, radio multiplier), 5..100 %; stretch the intervals."""
        mult = 1.0
        if ls.datarate:
            extra = SIGNATURE_BYTES if self.signing.signed_here(ls.ep) else 0
            const = var = 0.0
            for name, interval in ls.interval_us.items():
                bps = (FRAME_BYTES.get(name, 64) + extra) * 1e6 / interval
                if name in CONST_RATE:
                    const += bps
                else:
                    var += bps
            if var > 0:
                mult = min(1.0, (ls.datarate - const) / var)
        if ls.radio_seen_us is not None:
            mult = min(mult, ls.radio_mult)
        mult = min(1.0, max(RATE_MULT_MIN, mult))
        ls.rate_mult = mult
        if mult >= 1.0:
            ls.send_interval_us = dict(ls.interval_us)
        else:
            ls.send_interval_us = {name: (iv if name in CONST_RATE else int(iv / mult))
                                   for name, iv in ls.interval_us.items()}

    def _on_radio_status(self, ep, msg) -> None:
        """A telemetry radio's report (any source: SiK sends as 51/68): PX4's software throttling."""
        ls = self._by_ep.get(ep)
        if ls is None:
            return
        ls.radio = msg
        ls.radio_seen_us = self.fw.time_us
        if msg.txbuf < RADIO_CRITICAL_PCT:
            ls.radio_mult *= 0.80
        elif msg.txbuf < RADIO_LOW_PCT:
            ls.radio_mult *= 0.975
        elif msg.txbuf > RADIO_HALF_PCT:
            ls.radio_mult *= 1.025
        ls.radio_mult = min(1.0, max(RADIO_MULT_MIN, ls.radio_mult))
        self._update_rates(ls)

    def _on_setup_signing(self, ep, msg) -> None:
        applied, text = self.signing.setup_message(ep, msg)
        for ls in self.links:
            self._update_rates(ls)  # signed frames are larger
        self.statustext(6 if applied else 4, text)

    def task_link_emu(self, t_us: int) -> None:
        """Advance every emulated link to vehicle time t_us; hand what reached the vehicle to the handlers."""
        for ls in self._emulated:
            data = ls.emu.pump(t_us)
            if data:
                ep = ls.ep
                ep.stats.rx_bytes += len(data)
                msgs = ep.parse(data)
                if msgs:
                    self.handle(ep, msgs)

    def link_control(self, c) -> CommandResult:
        """COMMAND_LONG LINK_CONTROL_CMD (iolib.wire): take an emulated link down / up, or change its knobs.

        param1 action: 0 up, 1 down (param3 = for how many vehicle seconds; 0 / NaN = until up),
        2 set loss, burst, latency ms, jitter ms, baud (param3..7), 3 set corrupt, txbuf bytes,
        RADIO_STATUS Hz (param3..5); NaN keeps a value. param2: the link's index (the order of
        the fcu's links: api, gcs, extra0, ...).
        """
        nan = lambda x: x is None or x != x  # noqa: E731
        action = -1 if nan(c.param1) else int(c.param1)
        index = -1 if nan(c.param2) else int(c.param2)
        if not 0 <= index < len(self.links):
            return CommandResult(DENIED, f"link control: no link {index} (0..{len(self.links) - 1})")
        ls = self.links[index]
        if ls.emu is None:
            return CommandResult(DENIED, f"link control: link {ls.ep.name} is not emulated (give it a link spec)")
        emu = ls.emu.emu
        now = self.fw.time_us
        name = ls.ep.name
        if action == 0:
            emu.set_down(False, now)
            self.statustext(5, f"link {name}: up")
        elif action == 1:
            dur = None if nan(c.param3) or c.param3 <= 0 else int(c.param3 * 1e6)
            emu.set_down(True, now, dur)
            self.statustext(5, f"link {name}: down" + (f" for {c.param3:g} s" if dur else ""))
        elif action in (2, 3):
            keys = (("loss", "burst", "latency_us", "jitter_us", "baud") if action == 2
                    else ("corrupt", "txbuf", "radio_hz"))
            scale = {"latency_us": 1000, "jitter_us": 1000}
            changes = {}
            for key, value in zip(keys, (c.param3, c.param4, c.param5, c.param6, c.param7)):
                if nan(value):
                    continue
                v = value * scale.get(key, 1)
                changes[key] = int(round(v)) if key in ("latency_us", "jitter_us", "baud", "txbuf") else float(v)
            if "txbuf" in changes and changes["txbuf"] < 64:
                return CommandResult(DENIED, "link control: txbuf below 64 bytes")
            if any(changes.get(k, 0) < 0 for k in changes) or not 0 <= changes.get("loss", 0) <= 1 \
                    or not 0 <= changes.get("corrupt", 0) <= 1 or changes.get("burst", 1) < 1:
                return CommandResult(DENIED, "link control: value out of range")
            spec = emu.reconfigure(**changes)
            ls.spec = spec
            self._link_budget(ls)
            self.statustext(5, f"link {name}: {spec.describe()}")
        else:
            return CommandResult(DENIED, f"link control: unknown action {action} (0 up, 1 down, 2 / 3 set)")
        return CommandResult(ACCEPTED)

    def link_report(self) -> dict:
        """Per link: traffic, signing counters, rate control and (if emulated) the radios' statistics."""
        out = {}
        for ls in self.links:
            st = ls.ep.stats
            d = {"rx_msgs": st.rx_msgs, "rx_bad": st.rx_bad, "rx_rejected": st.rx_rejected, "tx_msgs": st.tx_msgs,
                 "tx_bytes": st.tx_bytes, "rate_mult": round(ls.rate_mult, 3), **self.signing.stats(ls.ep)}
            if ls.emu is not None:
                d["emulation"] = ls.emu.emu.stats()
            out[ls.ep.name] = d
        return out

    def close(self) -> None:
        """At exit: persist the signing timestamp; one line per link with something to say, on stderr."""
        self.signing.close()
        for name, d in self.link_report().items():
            emu = d.get("emulation")
            if emu is None and not d["signing"] and not d["rx_rejected"]:
                continue
            parts = [f"fcu: link {name}:"]
            if d["signing"] or d["rx_rejected"]:
                parts.append(f"signing {'on' if d['signing'] else 'off'}, {d['signed_ok']} signed ok, "
                             f"{d['unsigned_accepted']} unsigned accepted, {d['rejected']} rejected;")
            if emu is not None:
                dn, up = emu["down"], emu["up"]
                parts.append(f"emulated [{emu['spec']}]: down {dn.get('sent', 0)} sent, {dn.get('lost', 0)} lost, "
                             f"{dn.get('dropped_full', 0)} dropped (buffer full); up {up.get('sent', 0)} sent, "
                             f"{up.get('lost', 0)} lost; {emu['transitions']} down/up")
            parts.append(f"rate x{d['rate_mult']:.2f}")
            print(" ".join(parts), file=sys.stderr, flush=True)

    # -- plumbing ---------------------------------------------------------------
    def add_tasks(self, sched) -> None:
        self.sched = sched
        sched.add("telemetry", 250, 300, self.task_telemetry)
        if self._emulated:
            sched.add("link_emu", 250, 150, self.task_link_emu)

    def time_boot_ms(self) -> int:
        return self.fw.time_us // 1000

    def utc_us(self) -> int:
        return self._clock_utc_us()

    def load_pct(self) -> float:
        if self.sched is None:
            return 0.0
        return sum(s["period_share_pct"] for s in self.sched.report().values())

    def broadcast(self, msg) -> None:
        for ls in self.links:
            ls.ep.send(msg)

    def statustext(self, severity: int, text: str) -> None:
        """STATUSTEXT on every link; long texts in 50-character chunks (MAVLink 2 id/chunk_seq)."""
        data = text.encode("utf-8", "replace")
        if len(data) <= 50:
            self.broadcast(m.MAVLink_statustext_message(severity, data, 0, 0))
            return
        self._text_id = (getattr(self, "_text_id", 0) % 65535) + 1
        chunks = [data[i:i + 50] for i in range(0, len(data), 50)]
        if len(chunks[-1]) == 50:
            chunks.append(b"")  # the text ends with a NUL: an empty last chunk says so
        for seq, chunk in enumerate(chunks):
            self.broadcast(m.MAVLink_statustext_message(severity, chunk, self._text_id, seq))

    def flush_events(self) -> None:
        ev = self.fw.events
        if ev:
            for e in ev:
                self.statustext(e.severity, e.text)
            ev.clear()

    def send_heartbeats(self) -> None:
        hb = STREAMS["HEARTBEAT"].build(self)
        now = time.monotonic()
        for ls in self.links:
            ls.ep.send(hb)
            ls.last_heartbeat_wall = now

    # -- periodic ---------------------------------------------------------------
    def task_telemetry(self, t_us: int) -> None:
        self.flush_events()
        fw = self.fw
        if fw.home.version != self._home_version:
            self._home_version = fw.home.version
            msg = STREAMS["HOME_POSITION"].build(self)
            if msg is not None:
                self.broadcast(msg)
        ms = fw.mission
        if ms.reached:
            for seq in ms.reached:
                self.broadcast(m.MAVLink_mission_item_reached_message(seq))
            ms.reached.clear()
            self.broadcast(STREAMS["MISSION_CURRENT"].build(self))
        state = (ms.current, ms.state, len(ms.items))
        if state != self._mission_state:
            self._mission_state = state
            self.broadcast(STREAMS["MISSION_CURRENT"].build(self))
        built = {}
        wall = None
        for ls in self.links:
            if t_us < ls.next_any_us:
                continue  # nothing due on this link (the common case at 250 Hz)
            nxt = ls.next_us
            soonest = None
            for name, interval in ls.send_interval_us.items():
                due = nxt[name]
                if t_us >= due:
                    due = nxt[name] = t_us + interval if t_us - due > interval else due + interval
                    msg = built.get(name, _UNBUILT)
                    if msg is _UNBUILT:
                        msg = built[name] = STREAMS[name].build(self)
                    if msg is not None:
                        ls.ep.queue(msg)
                        if name == "HEARTBEAT":
                            if wall is None:
                                wall = time.monotonic()
                            ls.last_heartbeat_wall = wall
                if soonest is None or due < soonest:
                    soonest = due
            ls.next_any_us = soonest if soonest is not None else 1 << 62
            ls.ep.flush()
        self.params.tick()
        if self.missions.active:
            self.missions.tick(time.monotonic())

    def wall_tick(self, now: float) -> None:
        """Wall-clock duties: at least 1 Hz heartbeats (a paused vehicle stays connected)."""
        hb = None
        for ls in self.links:
            if now - ls.last_heartbeat_wall >= WALL_HEARTBEAT_S:
                if hb is None:
                    hb = STREAMS["HEARTBEAT"].build(self)
                ls.ep.send(hb)
                ls.last_heartbeat_wall = now
        self.flush_events()
        self.params.tick()
        self.missions.tick(now)
        for text in self.signing.tick(now):
            self.statustext(4, text)
        t_us = self.fw.time_us
        for ls in self.links:
            if ls.radio_seen_us is not None and t_us - ls.radio_seen_us > RADIO_TIMEOUT_US:
                ls.radio_seen_us = None  # the radio went quiet: PX4 forgets its multiplier
                ls.radio_mult = 1.0
                self._update_rates(ls)
            bad = ls.ep.stats.rx_bad
            if bad != ls.reported_bad and now - ls.bad_report_wall >= BAD_FRAME_REPORT_S:
                self.statustext(4, f"MAVLink link {ls.ep.name}: {bad - ls.reported_bad} malformed frames "
                                   f"dropped ({bad} in total)")
                ls.reported_bad, ls.bad_report_wall = bad, now
        cutoff = now - RETRANSMIT_MEMORY_S
        for key in [k for k, (t, _) in self._recent.items() if t < cutoff]:
            del self._recent[key]

    # -- input -------------------------------------------------------------------
    def _for_us(self, msg) -> bool:
        ts = getattr(msg, "target_system", 0)
        if ts not in (0, self.sysid):
            return False
        tc = getattr(msg, "target_component", 0)
        return tc in (0, 1)

    def handle(self, ep, msgs) -> None:
        for msg in msgs:
            h = self.handlers.get(msg.get_type())
            if h is not None and self._for_us(msg):
                h(ep, msg)

    def _on_heartbeat(self, ep, msg) -> None:
        if msg.type == m.MAV_TYPE_GCS:
            self.fw.commander.failsafes.gcs_heartbeat(self.fw.time_us)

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
        t_us = self.fw.time_us
        if c.command in commands.HANDLERS:
            result = commands.HANDLERS[c.command](self, c, t_us)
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

    def request_message(self, msg_id: int, ep, src, c) -> CommandResult:
        msg = self.build_requested(msg_id)
        if msg is None:
            return CommandResult(UNSUPPORTED if msg_id not in self.requestable_ids() else 1,
                                 f"message {msg_id} not available")
        ep.send(msg)
        return CommandResult(ACCEPTED)

    def requestable_ids(self) -> set:
        return set(MSG_IDS.values()) | {m.MAVLINK_MSG_ID_AUTOPILOT_VERSION, m.MAVLINK_MSG_ID_HIL_STATE_QUATERNION,
                                        m.MAVLINK_MSG_ID_FLIGHT_INFORMATION}

    def build_requested(self, msg_id: int):
        if msg_id == m.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return self.autopilot_version()
        if msg_id == m.MAVLINK_MSG_ID_HIL_STATE_QUATERNION:
            return self.truth
        if msg_id == m.MAVLINK_MSG_ID_FLIGHT_INFORMATION:
            c = self.fw.commander
            armed_utc = self.utc_us() - (self.fw.time_us - c.armed_since_us) if c.armed else 0
            return m.MAVLink_flight_information_message(self.time_boot_ms(), armed_utc, 0, 0, 0)
        name = NAMES_BY_ID.get(msg_id)
        if name is None:
            return None
        return STREAMS[name].build(self)

    def set_message_interval(self, ep, msg_id: int, interval_us: float) -> CommandResult:
        name = NAMES_BY_ID.get(msg_id)
        if name is None:
            return CommandResult(UNSUPPORTED, f"cannot stream message id {msg_id}")
        ls = self._by_ep[ep]
        if interval_us == 0:  # back to the default of this link
            default = ls.default_rates.get(name, 0)
            interval_us = 1e6 / default if default else -1
        if interval_us < 0:
            ls.interval_us.pop(name, None)
            self._update_rates(ls)
            return CommandResult(ACCEPTED)
        ls.interval_us[name] = max(1000, int(interval_us))
        ls.next_us[name] = self.fw.time_us
        ls.next_any_us = self.fw.time_us
        self._update_rates(ls)
        return CommandResult(ACCEPTED)

    def get_message_interval(self, ep, msg_id: int) -> CommandResult:
        """MESSAGE_INTERVAL for `msg_id` on this link: interval us (vehicle time), -1 off, 0 not available."""
        name = NAMES_BY_ID.get(msg_id)
        if name is None:
            interval = 0
        else:
            interval = self._by_ep[ep].interval_us.get(name, -1)
        ep.send(m.MAVLink_message_interval_message(max(0, msg_id), interval))
        return CommandResult(ACCEPTED)

    def autopilot_version(self):
        caps = (m.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | m.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | m.MAV_PROTOCOL_CAPABILITY_MISSION_INT | m.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | m.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE | m.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                | m.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | m.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT | m.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | m.MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION)
        custom = list(b"fcuemu\x00\x00")
        return m.MAVLink_autopilot_version_message(caps, FLIGHT_SW_VERSION, 0, 0, 0, custom, [0] * 8, [0] * 8,
                                                   0, 0, 0x4643550000000000 + self.sysid, [0] * 18)

    # -- time control relay -------------------------------------------------------------
    def _relay_sim_control(self, ep, c, src) -> None:
        pending = [r for r in self._sim_requests if r[1] == src and r[2] == c.command]
        if pending and getattr(c, "confirmation", 0):
            self._ack(ep, c.command, IN_PROGRESS, src)  # still working on the first copy
            return
        if self._forward_to_sim is None:
            self._ack(ep, c.command, UNSUPPORTED, src)
            return
        self._sim_requests.append((ep, src, c.command))
        self._forward_to_sim(m.MAVLink_command_long_message(0, 0, c.command, 0, c.param1, c.param2, c.param3,
                                                            c.param4, c.param5, c.param6, c.param7))
        if c.command == SIM_CONTROL_CMD and c.param1 == SIM_STEP:  # a step: tell the client it may take a while
            self._ack(ep, c.command, IN_PROGRESS, src)

    def on_sim_ack(self, ack) -> None:
        for i, (ep, src, command) in enumerate(self._sim_requests):
            if command == ack.command:
                break
        else:
            return
        del self._sim_requests[i]
        self._recent[(src, ack.command)] = (time.monotonic(), CommandResult(ack.result))
        self._ack(ep, ack.command, ack.result, src, 0, ack.result_param2)

    def on_truth(self, msg) -> None:
        self.truth = msg
