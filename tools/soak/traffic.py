"""Hostile and heavy traffic against a hovering vehicle, one MAVLink port at a time, and its figures.

Stretches of a hover (tools/soak/hover.py), each on a vehicle of its own (or, `shared`, all on one,
for a quick run): a calm one (the baseline); fuzz (tools/soak/fuzz.py) at the fcu's API link, its
GCS link, its GCS link over a serial line (a vserial pty pair, the fcu's end raw, no radio
emulation in the way) and at both ends of the HIL link from a stranger; a flood of valid messages
at a fixed rate at the GCS link. Each row: what was sent, what the kernel dropped at the receiving
socket (or refused: a paired HIL socket takes datagrams from its peer only), what the fcu's link
counted (valid messages, stretches of garbage), the hover's altitude error and drift over the
stretch, task overruns, the sim's re-sent steps, and whether the vehicle was alive and answered a
command afterwards.
"""

from __future__ import annotations

import os
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from .fuzz import Fuzzer  # noqa: E402
from .hover import Hover, overruns  # noqa: E402
from .senders import PtySender, UdpSender, send_frames  # noqa: E402


def _refused() -> int:
    """The host's count of UDP datagrams no socket took (/proc/net/snmp NoPorts)."""
    try:
        with open("/proc/net/snmp") as f:
            rows = [line.split() for line in f if line.startswith("Udp:")]
        return int(rows[1][rows[0].index("NoPorts")])
    except (OSError, IndexError, ValueError):
        return -1


class _Alternate:
    """Datagrams to several receivers in turn."""

    def __init__(self, senders):
        self.senders, self.i = senders, 0

    def send(self, data: bytes) -> None:
        self.senders[self.i % len(self.senders)].send(data)
        self.i += 1


def _flood_datagram(sysid: int) -> tuple[bytes, int]:
    """Ten valid, harmless messages of the kinds a busy ground station sends, in one datagram."""
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    msgs = [mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                              mavlink.MAV_STATE_ACTIVE, 3),
            mavlink.MAVLink_param_request_read_message(sysid, 1, b"MPC_XY_VEL_MAX", -1),
            mavlink.MAVLink_timesync_message(0, 123456789),
            mavlink.MAVLink_ping_message(1000, 1, 0, 0),
            mavlink.MAVLink_request_data_stream_message(200, 1, 0, 0, 0)] * 2
    data = b""
    for msg in msgs:
        data += msg.pack(mav)
        mav.seq = (mav.seq + 1) & 0xFF
    return data, len(msgs)


def _stretch(h: Hover, name: str, port: str, link: str | None, fn) -> dict:
    """Run `fn()` (-> dict of what was sent) over a stretch of the hover; the row, less the vehicle's totals."""
    row = {"phase": name, "port": port, "link": link, "window": len(h.windows)}
    row.update(h.window(fn))
    row["alive"] = h.alive()
    row["answered"] = row["alive"] and h.answers()
    return row


def calm(h: Hover, seconds: float) -> dict:
    return _stretch(h, "calm (baseline)", "-", None, lambda: (time.sleep(seconds), {
        "frames": 0, "datagrams": 0, "wall_s": seconds, "rate": 0.0})[1])


def fuzz_udp(h: Hover, link: str, frames: int, seed: int) -> dict:
    fz = Fuzzer(seed, target_sysid=h.v.sysid)
    sender = UdpSender(h.port(link))
    row = _stretch(h, f"fuzz {link}", f"udp {link}", link, lambda: send_frames(sender, fz.datagram, frames))
    row.update(kernel_drops=sender.drops(), **fz.frames)
    sender.close()
    return row


def fuzz_serial(h: Hover, frames: int, seed: int) -> dict:
    fz = Fuzzer(seed, target_sysid=h.v.sysid)
    sender = PtySender(h.running.gcs_device)
    row = _stretch(h, "fuzz gcs over serial", f"serial {h.v.spec.gcs_serial_baud} baud", "gcs",
                   lambda: send_frames(sender, lambda: fz.datagram(max_bytes=512), frames))
    row.update(fz.frames)
    sender.close()
    return row


def fuzz_hil(h: Hover, frames: int, seed: int) -> dict:
    """From a stranger at both ends of the HIL link (the sim's port and the fcu's)."""
    fz = Fuzzer(seed, target_sysid=h.v.sysid)
    ports = [p for p in (h.running.sim_ready["port"], h.running.fcu_ready.get("hil_port")) if p]
    senders = [UdpSender(p, paced=False) for p in ports]
    refused0 = _refused()
    row = _stretch(h, "fuzz hil from a stranger", "udp hil (sim and fcu ends)", None,
                   lambda: send_frames(_Alternate(senders), fz.datagram, frames))
    row.update(kernel_refused=_refused() - refused0 if refused0 >= 0 else None, **fz.frames)
    for s in senders:
        s.close()
    return row


def flood(h: Hover, rate: float, seconds: float) -> dict:
    datagram, k = _flood_datagram(h.v.sysid)
    sender = UdpSender(h.port("gcs"), paced=False)
    replies = [0]

    def make():
        replies[0] += len(sender.recv_all())
        return datagram, k

    row = _stretch(h, "flood of valid messages", "udp gcs", "gcs",
                   lambda: send_frames(sender, make, int(rate * seconds), rate=rate))
    row.update(kernel_drops=sender.drops(), reply_datagrams=replies[0], target_rate=rate)
    sender.close()
    return row


def _finish(h: Hover, rows: list) -> list:
    res = h.finish()
    for row in rows:
        row.update(res["windows"][row.pop("window")])
        row.update(overruns(res["fcu"]), sim_resends=res["sim"].get("resends"),
                   sim_strangers=res["sim"].get("strangers"), vehicle_stretches=len(res["windows"]))
        link = row.pop("link")
        if link:
            stats = (res["fcu"].get("links") or {}).get(link, {})
            row.update(fcu_rx_msgs=stats.get("rx_msgs"), fcu_rx_bad=stats.get("rx_bad"),
                       fcu_rx_bytes=stats.get("rx_bytes"))
    return rows


def run(seed: int, frames: int, flood_rate: float, flood_s: float, calm_s: float, shared: bool = False,
        only=None, log=None) -> list:
    """Every stretch; the rows in order. `shared`: one vehicle for all UDP stretches (the fcu's link
    counters and overruns are then that vehicle's totals)."""
    plan = [("calm", None), ("api", None), ("gcs", None), ("serial", {"gcs_serial_baud": 921600,
                                                                     "gcs_link_spec": "none"}),
            ("hil", None), ("flood", None)]
    plan = [p for p in plan if only is None or p[0] in only]
    rows = []
    shared_h = None
    for i, (what, spec) in enumerate(plan):
        t0 = time.monotonic()
        if spec is None and shared:
            if shared_h is None:
                shared_h = (Hover(seed=seed), [])
            h, bucket = shared_h
        else:
            h, bucket = Hover(seed=seed + i, **(spec or {})), []
        try:
            if what == "calm":
                row = calm(h, calm_s)
            elif what in ("api", "gcs"):
                row = fuzz_udp(h, what, frames, seed + i)
            elif what == "serial":
                row = fuzz_serial(h, frames, seed + i)
            elif what == "hil":
                row = fuzz_hil(h, frames, seed + i)
            else:
                row = flood(h, flood_rate, flood_s)
        except BaseException:
            h.close()
            raise
        bucket.append(row)
        if not (spec is None and shared):
            rows += _finish(h, bucket)
        if log:
            log(f"  {row['phase']}: {row.get('frames', 0)} frames in {row.get('wall_s', 0):.1f} s "
                f"({time.monotonic() - t0:.0f} s with the vehicle's start)")
    if shared_h is not None:
        rows = _finish(*shared_h) + rows
    return rows
