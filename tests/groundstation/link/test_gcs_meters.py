"""Packet loss from sequence gaps, rates, RTT, the vehicle's clock rate."""

from fcuemu.groundstation.link.meters import ClockRate, RateMeter, RttMeter, SeqTracker, loss_from_sequence, seq_gap


def test_gcs_seq_gap_basic_and_wraparound():
    assert seq_gap(5, 6) == 0
    assert seq_gap(5, 8) == 2
    assert seq_gap(254, 1) == 2  # 255, 0 lost across the wrap
    assert seq_gap(255, 0) == 0
    assert seq_gap(10, 9) == 0  # a step back is a duplicate / reorder, not 255 lost
    assert seq_gap(10, 10) == 0


def test_gcs_loss_from_sequence_counts_gaps():
    seqs = list(range(0, 100))
    del seqs[10:13]  # 3 lost
    del seqs[50]  # 1 lost
    received, lost = loss_from_sequence(seqs)
    assert (received, lost) == (96, 4)
    t = SeqTracker()
    for s in seqs:
        t.feed(s)
    assert abs(t.loss_pct - 100 * 4 / 100) < 1e-9 and not t.stuck


def test_gcs_loss_across_many_wraps_and_duplicates():
    t = SeqTracker()
    n = 0
    for i in range(1000):
        if i % 7 == 3:
            continue  # every 7th frame lost
        t.feed(i % 256)
        n += 1
        if i % 50 == 0:
            t.feed(i % 256)  # a duplicate
    assert t.lost == sum(1 for i in range(1000) if i % 7 == 3 and i < 999)
    assert t.repeats == len([i for i in range(0, 1000, 50) if i % 7 != 3])


def test_gcs_stuck_sequence_is_not_loss():
    t = SeqTracker()
    for _ in range(50):
        t.feed(0)  # a sender that never increments its sequence number
    assert t.stuck and t.loss_pct is None and t.lost == 0


def test_gcs_rate_meter_window():
    r = RateMeter(window_s=2.0)
    for k in range(100):
        r.feed("ATTITUDE", k * 0.05)  # 20 Hz for 5 s
    for k in range(5):
        r.feed("HEARTBEAT", k * 1.0)
    rates = r.rates(now=4.95)
    assert abs(rates["ATTITUDE"] - 20.0) < 1.0
    assert 0.4 <= rates["HEARTBEAT"] <= 1.0


def test_gcs_rtt_meter_matches_echo():
    m = RttMeter()
    m.sent(111, 10.0)
    m.sent(222, 10.5)
    assert m.answer(999, 10.6) is None  # not ours
    assert abs(m.answer(222, 10.52) - 0.02) < 1e-9
    assert m.summary()["samples"] == 1 and abs(m.summary()["last_ms"] - 20.0) < 1e-6


def test_gcs_clock_rate_estimates_speed_factor():
    c = ClockRate(min_span_s=0.5)
    for k in range(40):
        c.feed(k * 0.1, k * 0.1 * 8.0)  # vehicle clock at 8x
    assert abs(c.rate - 8.0) < 1e-6
    c.feed(4.1, 0.0)  # the vehicle rebooted
    assert c.rate is None
