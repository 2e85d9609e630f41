"""The fcu's ground links (API, GCS, extra endpoints): per-link stream tables, PX4's rate control,
radio feedback, link emulation and signing, and the link-control command.

Per link, as PX4's MAVLink module: a telemetry budget (`datarate`, bytes/s: the link
spec's, else half of a serial or emulated line's baud / 10) scales the streams down when
their estimated bandwidth exceeds it, and RADIO_STATUS from a telemetry radio on the link
(a real SiK, or the emulator's) scales them further while the radio's transmit buffer
runs low (txbuf < 25 %: x0.8, < 35 %: x0.975, > 50 %: x1.025 per report, 1..100 %); the
product, 5..100 %, stretches every stream's interval except HEARTBEAT's. A link whose
spec asks for emulation runs through a LinkEmulator (linkemu.py, wrapped by emulated.py), advanced every tick by
the `link_emu` task; MAVLink 2 signing (signing.py) is applied to every link here.
"""

from __future__ import annotations

import sys

from fcuemu.iolib.wire import LINK_DOWN, LINK_SET, LINK_SET_RADIO, LINK_UP

from ..commander.result import ACCEPTED, DENIED, CommandResult
from .emulated import EmulatedTransport
from .linkemu import LinkEmulator
from .linkspec import LinkConfig, link_spec_for
from .signing import VehicleSigning
from .streams import CONST_RATE, FRAME_BYTES, NORMAL_RATES, ONBOARD_RATES, SIGNATURE_BYTES

BAD_FRAME_REPORT_S = 5.0  # at most one "malformed frames" STATUSTEXT per link per this many wall seconds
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


class Links:
    """The ground links of one vehicle, their rate control, emulation and signing."""

    def __init__(self, endpoints, *, clock_us, statustext, onboard_links=("api",),
                 link_config: LinkConfig | None = None):
        self._vehicle_us = clock_us
        # The links' clock: vehicle time, plus what restores took back (time_jump), so that a
        # radio's timeline never runs backwards.
        self.clock_offset_us = 0
        self.clock_us = lambda: self._vehicle_us() + self.clock_offset_us
        self.statustext = statustext
        self.links = [LinkState(ep, ONBOARD_RATES if ep.name in onboard_links else NORMAL_RATES) for ep in endpoints]
        self.by_ep = {ls.ep: ls for ls in self.links}
        cfg = link_config or LinkConfig()
        self.signing = VehicleSigning(cfg.signing_file, cfg.signing_key)
        self.emulated: list[LinkState] = []
        for i, ls in enumerate(self.links):
            self._setup(ls, i, cfg)

    def __iter__(self):
        return iter(self.links)

    def broadcast(self, msg) -> None:
        for ls in self.links:
            ls.ep.send(msg)

    # -- set-up and budgets ---------------------------------------------------------------
    def _setup(self, ls: LinkState, index: int, cfg: LinkConfig) -> None:
        ep = ls.ep
        spec = ls.spec = link_spec_for(ep, cfg)
        transport = ep.transport
        trusted = getattr(transport, "kind", "") == "serial"
        if spec is not None and spec.trusted is not None:
            trusted = spec.trusted
        if spec is not None and spec.emulated:
            emu = LinkEmulator(ep.name, spec, cfg.seed, self.clock_us)
            ep.transport = ls.emu = EmulatedTransport(transport, emu)
            ep.datagram = True  # the emulator hands over whole frames
            self.emulated.append(ls)
        self.signing.attach(ep, index, trusted, spec.signing if spec is not None else True)
        self._budget(ls)

    def _budget(self, ls: LinkState) -> None:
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
        self.update_rates(ls)

    def update_rates(self, ls: LinkState) -> None:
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

    # -- what the links report ----------------------------------------------------------------
    def on_radio_status(self, ep, msg) -> None:
        """A telemetry radio's report (any source: SiK sends as 51/68): PX4's software throttling."""
        ls = self.by_ep.get(ep)
        if ls is None:
            return
        ls.radio = msg
        ls.radio_seen_us = self.clock_us()
        if msg.txbuf < RADIO_CRITICAL_PCT:
            ls.radio_mult *= 0.80
        elif msg.txbuf < RADIO_LOW_PCT:
            ls.radio_mult *= 0.975
        elif msg.txbuf > RADIO_HALF_PCT:
            ls.radio_mult *= 1.025
        ls.radio_mult = min(1.0, max(RADIO_MULT_MIN, ls.radio_mult))
        self.update_rates(ls)

    def on_setup_signing(self, ep, msg) -> None:
        applied, text = self.signing.setup_message(ep, msg)
        for ls in self.links:
            self.update_rates(ls)  # signed frames are larger
        self.statustext(6 if applied else 4, text)

    def time_jump(self, old_us: int, t_us: int) -> None:
        """Vehicle time went from old_us to t_us (a restore): every stream is due at once; the
        links' clock keeps running forward (what is on its way over a radio still arrives)."""
        self.clock_offset_us += max(0, old_us - t_us)
        for ls in self.links:
            ls.next_us = dict.fromkeys(ls.next_us, t_us)
            ls.next_any_us = t_us

    def pump_emulated(self, t_us: int, handle) -> None:
        """Advance every emulated link to vehicle time t_us; hand what reached the vehicle to `handle(ep, msgs)`."""
        t_us += self.clock_offset_us
        for ls in self.emulated:
            data = ls.emu.pump(t_us)
            if data:
                ep = ls.ep
                ep.stats.rx_bytes += len(data)
                msgs = ep.parse(data)
                if msgs:
                    handle(ep, msgs)

    def wall_tick(self, now: float) -> None:
        """Wall-clock duties: forget a radio gone quiet, report malformed frames, signing's own."""
        for text in self.signing.tick(now):
            self.statustext(4, text)
        t_us = self.clock_us()
        for ls in self.links:
            if ls.radio_seen_us is not None and t_us - ls.radio_seen_us > RADIO_TIMEOUT_US:
                ls.radio_seen_us = None  # the radio went quiet: PX4 forgets its multiplier
                ls.radio_mult = 1.0
                self.update_rates(ls)
            bad = ls.ep.stats.rx_bad
            if bad != ls.reported_bad and now - ls.bad_report_wall >= BAD_FRAME_REPORT_S:
                self.statustext(4, f"MAVLink link {ls.ep.name}: {bad - ls.reported_bad} malformed frames "
                                   f"dropped ({bad} in total)")
                ls.reported_bad, ls.bad_report_wall = bad, now

    # -- COMMAND_LONG LINK_CONTROL_CMD -------------------------------------------------------------
    def link_control(self, c) -> CommandResult:
        """COMMAND_LONG LINK_CONTROL_CMD (iolib.wire): take an emulated link down / up, or change its knobs.

        param1 action: LINK_UP, LINK_DOWN (param3 = for how many vehicle seconds; 0 / NaN = until
        up), LINK_SET loss, burst, latency ms, jitter ms, baud (param3..7), LINK_SET_RADIO corrupt,
        txbuf bytes, RADIO_STATUS Hz (param3..5); NaN keeps a value. param2: the link's index (the
        order of the fcu's links: api, gcs, extra0, ...).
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
        now = self.clock_us()
        name = ls.ep.name
        if action == LINK_UP:
            emu.set_down(False, now)
            self.statustext(5, f"link {name}: up")
        elif action == LINK_DOWN:
            dur = None if nan(c.param3) or c.param3 <= 0 else int(c.param3 * 1e6)
            emu.set_down(True, now, dur)
            self.statustext(5, f"link {name}: down" + (f" for {c.param3:g} s" if dur else ""))
        elif action in (LINK_SET, LINK_SET_RADIO):
            keys = (("loss", "burst", "latency_us", "jitter_us", "baud") if action == LINK_SET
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
            self._budget(ls)
            self.statustext(5, f"link {name}: {spec.describe()}")
        else:
            return CommandResult(DENIED, f"link control: unknown action {action} (0 up, 1 down, 2 / 3 set)")
        return CommandResult(ACCEPTED)

    # -- reports ---------------------------------------------------------------------------
    def report(self) -> dict:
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
        for name, d in self.report().items():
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
