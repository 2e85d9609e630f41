"""Text rendering of a vehicle snapshot: the `status` screen, the `watch` dashboard, the shell's status line.

Pure: snapshots (dicts from `VehicleState.snapshot()` and `Link.link_snapshot()`) in,
lines of text out. No colours unless asked, so the output is the same in a pipe.
"""

from __future__ import annotations


def _f(v, fmt: str = ".1f", unit: str = "", none: str = "?") -> str:
    if v is None:
        return none
    try:
        return f"{v:{fmt}}{unit}"
    except (TypeError, ValueError):
        return f"{v}{unit}"


def armed_word(s: dict) -> str:
    a = s.get("armed")
    return "?" if a is None else ("ARMED" if a else "disarmed")


def link_words(link: dict | None) -> str:
    if not link:
        return "?"
    parts = []
    rtt = link.get("rtt_ms")
    parts.append(f"rtt {_f(rtt, '.1f', ' ms')}")
    if link.get("seq_stuck"):
        parts.append("loss n/a (vehicle sequence numbers do not advance)")
    else:
        parts.append(f"loss {_f(link.get('loss_pct'), '.1f', '%')}")
    age = link.get("heartbeat_age_s")
    parts.append(f"heartbeat {_f(age, '.1f', ' s ago')}")
    rate = link.get("vehicle_clock_rate")
    if rate is not None and abs(rate - 1.0) > 0.05:
        parts.append(f"vehicle clock x{rate:.1f}")
    return ", ".join(parts)


def status_lines(s: dict, link: dict | None = None, texts=(), title: str | None = None) -> list[str]:
    lines = []
    head = title or f"Vehicle {s.get('sysid')}"
    ident = " ".join(x for x in (s.get("autopilot"), s.get("vehicle_type")) if x)
    lines.append(f"{head}" + (f" ({ident})" if ident else ""))
    state_bits = [armed_word(s)]
    if s.get("landed_state"):
        state_bits.append(s["landed_state"])
    if s.get("system_status"):
        state_bits.append(s["system_status"])
    lines.append(f"  Mode      {s.get('mode', '?'):<16} {', '.join(state_bits)}")
    pre = s.get("prearm_ok")
    if pre is not None or s.get("sensors_unhealthy"):
        bad = s.get("sensors_unhealthy") or []
        word = "ready to arm" if pre else "not ready to arm"
        lines.append(f"  Checks    {word}" + (f"; unhealthy: {', '.join(bad)}" if bad else ""))
    if "lat" in s:
        lines.append(f"  Position  {s['lat']:.7f}, {s['lon']:.7f}   alt {_f(s.get('alt'), '.1f', ' m')} above home, "
                     f"{_f(s.get('alt_amsl'), '.1f', ' m')} AMSL")
    else:
        lines.append("  Position  no global position yet")
    if "home_lat" in s:
        lines.append(f"  Home      {s['home_lat']:.7f}, {s['home_lon']:.7f}   {s['home_alt_amsl']:.1f} m AMSL, "
                     f"{_f(s.get('home_dist'), '.1f', ' m')} away")
    if "roll" in s:
        lines.append(f"  Attitude  roll {s['roll']:+6.1f}  pitch {s['pitch']:+6.1f}  yaw {s['yaw']:+7.1f} deg   "
                     f"heading {_f(s.get('heading'), '.0f', ' deg')}")
    lines.append(f"  Speed     ground {_f(s.get('groundspeed'), '.1f', ' m/s')}  "
                 f"climb {_f(s.get('climb'), '+.1f', ' m/s')}  throttle {_f(s.get('throttle'), '.0f', '%')}")
    lines.append(f"  Battery   {_f(s.get('voltage'), '.2f', ' V')}  {_f(s.get('battery_pct'), '.0f', '%')}  "
                 f"{_f(s.get('current'), '.1f', ' A')}")
    if "gps_fix" in s:
        lines.append(f"  GPS       {s.get('gps_fix_name')} fix, {_f(s.get('sats'), 'd', ' sats')}, "
                     f"eph {_f(s.get('eph_m'), '.1f', ' m')}")
    if "mission_seq" in s:
        total = s.get("mission_total", 0)
        cur = f"item {s['mission_seq']} of {total}" if total else "no items"
        lines.append(f"  Mission   {cur}, {s.get('mission_state', '?')}")
    if link is not None:
        lines.append(f"  Link      {link_words(link)}")
    texts = list(texts)
    if texts:
        lines.append("  Messages")
        for t in texts:
            lines.append(f"    [{t.severity_name}] {t.text}")
    return lines


def status_line(s: dict, link: dict | None = None, width: int = 120) -> str:
    """One line for the shell's top bar."""
    bits = [f"sys {s.get('sysid')}", s.get("mode", "?"), armed_word(s)]
    if "alt" in s:
        bits.append(f"alt {s['alt']:.1f} m")
    if "groundspeed" in s:
        bits.append(f"gs {s['groundspeed']:.1f} m/s")
    if "battery_pct" in s:
        bits.append(f"bat {s['battery_pct']:.0f}%")
    if "gps_fix_name" in s:
        bits.append(f"gps {s['gps_fix_name']}/{s.get('sats')}")
    if link:
        if link.get("rtt_ms") is not None:
            bits.append(f"rtt {link['rtt_ms']:.0f} ms")
        age = link.get("heartbeat_age_s")
        if age is not None and age > 3.0:
            bits.append(f"NO HEARTBEAT {age:.0f} s")
    line = " | ".join(str(b) for b in bits)
    return line[:width]


def sik_dbm(value: int) -> float:
    """A SiK radio's RSSI / noise register value in dBm (Si1000: value / 1.9 - 127)."""
    return value / 1.9 - 127.0


def link_lines(link: dict) -> list[str]:
    lines = [f"Link {link.get('url')}"]
    dur = link.get("duration_s")
    if dur is not None:
        lines.append(f"  measured       {dur:.1f} s")
    if link.get("seq_stuck"):
        lines.append("  packet loss    n/a: the vehicle's sequence numbers do not advance (every frame has the same "
                     "seq), so gaps cannot be counted")
    else:
        lines.append(f"  packet loss    {_f(link.get('loss_pct'), '.2f', '%')} ({link.get('lost', 0)} lost of "
                     f"{link.get('received', 0) + link.get('lost', 0)})")
    rtt = link.get("rtt")
    if rtt:
        lines.append(f"  round trip     {rtt['median_ms']:.1f} ms median, {rtt['min_ms']:.1f}..{rtt['max_ms']:.1f} ms "
                     f"({rtt['samples']} TIMESYNC)")
    else:
        lines.append("  round trip     no TIMESYNC answer")
    if link.get("vehicle_clock_rate") is not None:
        lines.append(f"  vehicle clock  x{link['vehicle_clock_rate']:.2f} of wall time")
    if link.get("rx_bytes_per_s") is not None:
        lines.append(f"  traffic        {link['rx_bytes_per_s'] / 1024:.1f} KiB/s in, "
                     f"{link.get('rx_bad', 0)} bad frames")
    sg = link.get("signing")
    if sg:
        if sg.get("enabled"):
            lines.append(f"  signing        on, key {sg.get('fingerprint')}: from the vehicle "
                         f"{sg.get('signed_from_vehicle', 0)} signed, {sg.get('unsigned_from_vehicle', 0)} unsigned; "
                         f"all sources {sg.get('signed_ok', 0)} accepted, {sg.get('rejected', 0)} rejected "
                         f"(bad signature / replay), {sg.get('unsigned', 0)} unsigned")
        else:
            lines.append("  signing        off (no key in this session)")
    radio = link.get("radio")
    if radio:
        lines.append(f"  radio          {radio['sysid']}/{radio['compid']}: rssi {radio['rssi']} "
                     f"(~{sik_dbm(radio['rssi']):.0f} dBm), remote {radio['remrssi']}, noise {radio['noise']} / "
                     f"{radio['remnoise']}, txbuf {radio['txbuf_pct']}% free, {radio['rxerrors']} rx errors, "
                     f"{radio['fixed']} fixed")
    rates = link.get("rates_hz") or {}
    if rates:
        lines.append("  message rates (Hz)")
        for name, hz in sorted(rates.items(), key=lambda kv: (-kv[1], kv[0])):
            lines.append(f"    {name:<28} {hz:8.2f}")
    return lines
