"""Link emulation (fcu/mavlink: linkspec.py, linkemu.py, emulated.py) in vehicle time: bandwidth, buffer, loss,
latency, corruption, down/up, RADIO_STATUS, determinism; and the fcu's PX4-style rate control on top of it
(in-process, with the plant)."""

import statistics

import pytest

from fcuemu.fcu.mavlink.dialect import mavlink as m
from fcuemu.fcu.mavlink.endpoint import Endpoint
from fcuemu.fcu.mavlink.emulated import EmulatedTransport
from fcuemu.fcu.mavlink.linkemu import RADIO_COMPID, RADIO_SYSID, LinkEmulator, sik_units
from fcuemu.fcu.mavlink.linkspec import LinkConfig, LinkSpecError, parse_link_spec, split_url

TICK = 4000


class Clock:
    def __init__(self):
        self.t = 0

    def __call__(self):
        return self.t


def frames(n, size_payload=20, sysid=1):
    tx = m.MAVLink(None, srcSystem=sysid, srcComponent=1)
    out = []
    for i in range(n):
        msg = m.MAVLink_param_request_read_message(1, 1, ("P%d" % i).encode().ljust(16, b"x")[:16], i)
        out.append(msg.pack(tx))
        tx.seq = (tx.seq + 1) & 0xFF
    return out


def run(emu, clock, seconds, per_tick=(), start=0):
    """Offer frames each tick (a list per tick, cycled); returns [(t_us, frame)] delivered to the ground."""
    got = []
    for k in range(int(seconds * 1e6 / TICK)):
        clock.t = start + k * TICK
        for f in per_tick:
            emu.offer_down(f)
        for f in emu.step(clock.t):
            got.append((clock.t, f))
    return got


# -- the spec ------------------------------------------------------------------------------------------------
def test_spec_syntax_presets_and_errors():
    s = parse_link_spec("baud=57600,loss=0.1,burst=3,latency=80ms,jitter=20ms,duplex=full")
    assert (s.baud, s.loss, s.burst, s.latency_us, s.jitter_us, s.duplex) == (57600, 0.1, 3.0, 80000, 20000, "full")
    assert s.emulated and s.describe() == "baud=57600,loss=0.1,burst=3,latency=80ms,jitter=20ms,duplex=full"
    assert parse_link_spec(s.describe()).describe() == s.describe()
    s = parse_link_spec("sik,loss=5%,latency=0.05s,jitter=500us,ecc,corrupt=1%")
    assert (s.baud, s.txbuf, s.radio_hz, s.loss, s.latency_us, s.jitter_us, s.ecc, s.corrupt) == \
        (57600, 2048, 1.0, 0.05, 50000, 500, True, 0.01)
    assert parse_link_spec("baud=57.6k").baud == 57600
    v = parse_link_spec("trusted,signing=off,datarate=1200")  # vehicle-side options only: not emulated
    assert v.trusted is True and v.signing is False and v.datarate == 1200 and not v.emulated
    assert parse_link_spec("none") is None and parse_link_spec("") is None and parse_link_spec(None) is None
    assert split_url("udpin:0.0.0.0:14560;loss=0.2") == ("udpin:0.0.0.0:14560", "loss=0.2")
    assert split_url("serial:/dev/pts/3:57600") == ("serial:/dev/pts/3:57600", "")
    for bad, why in (("loss=1.5", "probability"), ("speed=3", "unknown key"), ("burst=0.5", "at least 1"),
                     ("loss=0.8,burst=2", "not possible"), ("duplex=third", "full or half"), ("baud", "needs a value"),
                     ("txbuf=10", "out of range"), ("latency=-3ms", "negative")):
        with pytest.raises(LinkSpecError, match=why):
            parse_link_spec(bad)


def test_endpoint_url_carries_a_spec_and_a_bad_spec_opens_nothing():
    ep = Endpoint.open("x", "udpin:127.0.0.1:0;loss=0.2,latency=10ms", 1)
    try:
        assert ep.link_spec.loss == 0.2 and ep.link_spec.latency_us == 10000 and ep.transport.kind == "udpin"
    finally:
        ep.close()
    with pytest.raises(LinkSpecError):
        Endpoint.open("y", "udpin:127.0.0.1:0;lossy", 1)


def test_an_emulated_link_is_read_only_through_its_radio():
    """A datagram endpoint reads a plain socket directly (recv_nowait); an emulated one must not: what
    arrives goes to the radio model and reaches the vehicle when it is due (a link that is down drops it)."""
    import socket
    import time

    ep = Endpoint.open("x", "udpin:127.0.0.1:0;ideal", 1)
    clock = Clock()
    ep.transport = EmulatedTransport(ep.transport, LinkEmulator("x", ep.link_spec, 0, clock))  # as links.py does
    ep.datagram = True
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        frame = m.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(m.MAVLink(None, srcSystem=255, srcComponent=190))
        tx.sendto(frame, ("127.0.0.1", ep.transport.port))
        deadline = time.monotonic() + 5.0
        while not ep.transport.emu.up.stats["offered"]:
            assert ep.poll() == [], "read past the radio"
            assert time.monotonic() < deadline, "the datagram never reached the radio"
            time.sleep(0.01)
        clock.t = 10 * TICK
        assert ep.transport.pump(clock.t) == frame
    finally:
        tx.close()
        ep.close()


# -- bandwidth and the transmit buffer -----------------------------------------------------------------------
def test_bandwidth_is_the_baud_rate_and_a_full_buffer_drops():
    clock = Clock()
    emu = LinkEmulator("gcs", parse_link_spec("baud=57600,radio=0"), 1, clock)
    f = frames(1)[0]  # offered: 3 frames a tick = 750 frames/s, far beyond 5760 B/s
    got = run(emu, clock, 10.0, [f, f, f])
    rate = sum(len(x) for _, x in got) / 10.0
    assert 0.97 * 5760 <= rate <= 5760 + len(f) / 10.0, rate
    st = emu.down.stats
    assert st["dropped_full"] > 0 and st["sent"] == len(got)
    assert emu.down.queued <= 2048 and emu.down.free_pct <= 5
    # An unlimited link passes everything, at once.
    clock2 = Clock()
    emu2 = LinkEmulator("gcs", parse_link_spec("loss=0"), 1, clock2)
    got2 = run(emu2, clock2, 1.0, [f, f, f])
    assert len(got2) == 3 * 250 and emu2.down.stats["dropped_full"] == 0
    assert all(t == k // 3 * TICK for k, (t, _) in enumerate(got2))


def test_half_duplex_shares_one_channel():
    f = frames(1)[0]
    out = {}
    for duplex in ("full", "half"):
        clock = Clock()
        emu = LinkEmulator("gcs", parse_link_spec(f"baud=19200,duplex={duplex},radio=0"), 1, clock)
        down = 0
        for k in range(2500):
            clock.t = k * TICK
            emu.offer_down(f)
            emu.offer_up([f], clock.t)
            down += sum(len(x) for x in emu.step(clock.t))
        out[duplex] = (down / 10.0, len(emu.take_inbound()) / 10.0)
    assert out["full"][0] == pytest.approx(1920, rel=0.03) and out["full"][1] == pytest.approx(1920, rel=0.03)
    assert sum(out["half"]) == pytest.approx(1920, rel=0.03) and min(out["half"]) > 700


# -- loss, latency, jitter, corruption ----------------------------------------------------------------------------
def _loss_pattern(spec, n=20000, seed=5):
    clock = Clock()
    emu = LinkEmulator("gcs", parse_link_spec(spec), seed, clock)
    fs = frames(256)
    lost = []
    for k in range(n):
        clock.t = k * TICK
        emu.offer_down(fs[k % 256])
        lost.append(not emu.step(clock.t))
    return lost


def _bursts(lost):
    runs, n = [], 0
    for x in lost + [False]:
        if x:
            n += 1
        elif n:
            runs.append(n)
            n = 0
    return runs


def test_random_and_burst_loss_have_the_configured_mean_and_burst_length():
    indep = _loss_pattern("loss=0.2")
    assert sum(indep) / len(indep) == pytest.approx(0.2, abs=0.015)
    assert statistics.mean(_bursts(indep)) == pytest.approx(1 / 0.8, rel=0.1)  # geometric: 1 / (1 - p)
    ge = _loss_pattern("loss=0.2,burst=4")
    assert sum(ge) / len(ge) == pytest.approx(0.2, abs=0.03)
    assert statistics.mean(_bursts(ge)) == pytest.approx(4.0, rel=0.15)


def test_latency_and_jitter_keep_the_order():
    clock = Clock()
    emu = LinkEmulator("gcs", parse_link_spec("latency=80ms,jitter=20ms"), 2, clock)
    sent, got = {}, []
    fs = frames(200)
    for k in range(3000):
        clock.t = k * TICK
        if k < 200:
            emu.offer_down(fs[k])
            sent[fs[k]] = clock.t
        for f in emu.step(clock.t):
            got.append((clock.t, f))
    assert [f for _, f in got] == fs  # nothing lost, in order
    delays = [t - sent[f] for t, f in got]
    assert min(delays) >= 60000 - TICK and max(delays) <= 100000 + TICK
    assert max(delays) - min(delays) > 20000  # it does jitter


def test_corruption_fails_the_crc_and_ecc_repairs_single_flips():
    clock = Clock()
    emu = LinkEmulator("gcs", parse_link_spec("corrupt=0.3,ecc"), 3, clock)
    rx = Endpoint("ground", None, 255)
    fs = frames(256)
    good = 0
    for k in range(2000):
        clock.t = k * TICK
        emu.offer_down(fs[k % 256])
        for f in emu.step(clock.t):
            good += len(rx.parse(f))
    st = emu.down.stats
    assert st["damaged"] > 300 and st["fixed"] > 100
    assert good == 2000 - st["damaged"]  # every damaged frame was refused by pymavlink, every other one parsed
    assert rx.stats.rx_bad > 0


# -- down / up ----------------------------------------------------------------------------------------------------
def test_a_link_taken_down_carries_nothing_buffers_and_comes_back():
    clock = Clock()
    emu = LinkEmulator("gcs", parse_link_spec("baud=57600"), 1, clock)
    f = frames(1)[0]
    assert run(emu, clock, 1.0, [f])
    emu.set_down(True, clock.t, duration_us=2_000_000)
    during = run(emu, clock, 1.9, [f], start=clock.t + TICK)
    assert all(RADIO_SYSID == m.MAVLink(None).parse_char(x).get_srcSystem() for _, x in during)  # the radio only
    assert emu.down.free_pct < 10 and emu.down.stats["dropped_full"] > 0  # the buffer filled meanwhile
    statuses = [m.MAVLink(None).parse_char(x) for _, x in during]
    assert statuses and all(s.remrssi == 0 for s in statuses)
    after = run(emu, clock, 1.0, [f], start=clock.t + TICK)
    assert not emu.is_down and emu.transitions == 2
    assert sum(1 for _, x in after if x == f) > 100


# -- RADIO_STATUS ---------------------------------------------------------------------------------------------------
def test_radio_status_as_sik_reports_it():
    clock = Clock()
    emu = LinkEmulator("gcs", parse_link_spec("sik,loss=0.1,rssi=-70,noise=-95"), 1, clock)
    f = frames(1)[0]
    ground = run(emu, clock, 5.0, [f, f])
    reports = [msg for msg in (m.MAVLink(None).parse_char(x) for _, x in ground) if msg.get_type() == "RADIO_STATUS"]
    assert len(reports) == 5  # 1 Hz
    r = reports[-1]
    assert (r.get_srcSystem(), r.get_srcComponent()) == (RADIO_SYSID, RADIO_COMPID) and not r.get_signed()
    assert r.noise == sik_units(-95) and r.txbuf == 100  # the ground radio sent nothing
    errors = [x.rxerrors for x in reports]
    assert errors == sorted(errors) and 0 < errors[-1] <= emu.down.stats["lost"]  # what it lost from the air
    inbound = Endpoint("fcu", None, 1).parse(emu.take_inbound())
    air = [x for x in inbound if x.get_type() == "RADIO_STATUS"]
    assert len(air) == 5 and air[-1].txbuf < 50  # the air radio's buffer is filling (2 frames a tick at 57600)


# -- determinism ---------------------------------------------------------------------------------------------------
def _trace(seed, name):
    clock = Clock()
    emu = LinkEmulator(name, parse_link_spec("baud=57600,loss=0.2,burst=2,latency=30ms,jitter=10ms,corrupt=0.05"),
                       seed, clock)
    fs = frames(256)
    return [(t, x) for t, x in run(emu, clock, 5.0, fs[:3])]


def test_same_seed_same_link_same_fate_and_a_different_seed_or_link_differs():
    assert _trace(7, "gcs") == _trace(7, "gcs")
    assert _trace(7, "gcs") != _trace(8, "gcs")
    assert _trace(7, "gcs") != _trace(7, "extra0")


# -- the transport wrapper -------------------------------------------------------------------------------------------
class FakeInner:
    kind = "serial"
    baud = 57600
    description = "serial:/dev/null:57600"

    def __init__(self):
        self.sent, self.rx = [], b""

    def send(self, data):
        self.sent.append(data)

    def recv(self):
        data, self.rx = self.rx, b""
        return data

    def fileno(self):
        return -1

    def close(self):
        pass


def test_emulated_transport_frames_a_byte_stream_and_delivers_in_vehicle_time():
    clock = Clock()
    inner = FakeInner()
    tr = EmulatedTransport(inner, LinkEmulator("gcs", parse_link_spec("latency=20ms"), 1, clock))
    gcs = m.MAVLink(None, srcSystem=255, srcComponent=190)
    stream = b"".join(m.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(gcs) for _ in range(3))
    inner.rx = stream[:17]
    assert tr.recv() == b""
    inner.rx = stream[17:]
    tr.recv()
    assert len(tr.emu.up.queue) == 3  # split into frames by pymavlink, the partial one waited
    assert tr.pump(0) == b""
    clock.t = 20000
    assert tr.pump(20000) == stream
    frame = m.MAVLink_heartbeat_message(2, 12, 0, 0, 4, 3).pack(m.MAVLink(None, srcSystem=1, srcComponent=1))
    tr.send(frame)
    assert inner.sent == [] and tr.pump(24000) == b"" and inner.sent == []
    assert tr.pump(44000) == b"" and inner.sent == [frame]
    assert tr.baud == 57600 and tr.description.endswith(";latency=20ms")


# -- the fcu's rate control on an emulated radio (PX4's Mavlink::update_rate_mult), in-process ------------------------
class Sink:
    kind = "udpin"
    port = None
    description = "sink"

    def __init__(self):
        self.out = []

    def send(self, data):
        self.out.append(data)

    def recv(self):
        return b""

    def fileno(self):
        return -1


def _vehicle_on(spec):
    from fcuemu.fcu.mavlink.vehicle import VehicleInterface
    from fcuemu.fcu.tasks import SHELL, add_tasks
    from fcuemu.tools.mil import MilVehicle

    mil = MilVehicle("luukkonen", seed=1, log=False)
    ep = Endpoint("gcs", Sink(), 1)
    ep.link_spec = parse_link_spec(spec)
    v = VehicleInterface(mil.fw, [ep], sysid=1, link_config=LinkConfig(seed=1))
    add_tasks(mil.sched, v.tasks(), owners=(SHELL,), complete=False)
    return mil, v, v.links.links[0]


def _delivered(ls, since):
    out = ls.emu.inner.out
    msgs = Endpoint("ground", None, 255).parse(b"".join(out[since:]))
    return msgs, len(out)


def test_radio_txbuf_feedback_lowers_the_stream_rates_until_they_fit():
    # 9600 baud (960 B/s) against ~1.8 kB/s of default telemetry, no bandwidth budget: only RADIO_STATUS steers.
    mil, v, ls = _vehicle_on("baud=9600,datarate=1000000")
    mil.run_to(30_000_000)
    emu = ls.emu.emu
    drops = emu.down.stats["dropped_full"]
    assert drops > 0 and ls.rate_mult < 0.8  # it overflowed, then backed off
    n0 = len(ls.emu.inner.out)
    mil.run_to(60_000_000)
    msgs, _ = _delivered(ls, n0)
    assert emu.down.stats["dropped_full"] == drops  # settled: nothing dropped in the last 30 s
    hz = {t: sum(1 for x in msgs if x.get_type() == t) / 30.0 for t in ("ATTITUDE", "HEARTBEAT")}
    assert 2.0 < hz["ATTITUDE"] < 12.0 and hz["HEARTBEAT"] == pytest.approx(1.0, abs=0.05)
    used = sum(len(x) for x in ls.emu.inner.out[n0:]) / 30.0
    print(f"\n9600 baud, radio feedback only: rate x{ls.rate_mult:.2f}, ATTITUDE {hz['ATTITUDE']:.1f} Hz (15 asked), "
          f"{used:.0f} B/s = {100 * used / 960:.0f} % of the link, {drops} frames dropped while adapting")


def test_the_bandwidth_budget_keeps_a_slow_link_half_free():
    mil, v, ls = _vehicle_on("baud=9600")
    assert ls.datarate == 480 and ls.rate_mult < 0.3  # PX4's default MAV_x_RATE: half the line
    mil.run_to(20_000_000)
    assert ls.emu.emu.down.stats["dropped_full"] == 0
    msgs, _ = _delivered(ls, 0)
    used = sum(len(x.get_msgbuf()) for x in msgs if x.get_srcSystem() == 1) / 20.0
    assert used < 480 * 1.05
    # At 57600 baud the default streams fit the budget: full rates.
    _, _, fast = _vehicle_on("baud=57600")
    assert fast.rate_mult == 1.0 and fast.datarate == 2880
