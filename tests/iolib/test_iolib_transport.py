"""The shared transports: URL forms, UDP both ways, one-call waits, TCP server and client, atomic files."""

import os
import select
import time

import pytest

from fcuemu.iolib.files import atomic_write
from fcuemu.iolib.transport import TcpClient, TransportError, UdpIn, open_raw_pty, open_transport, parse_url


@pytest.mark.parametrize("url,expected", [
    ("udpin:0.0.0.0:14550", ("udpin", "0.0.0.0", 14550)), ("udp:127.0.0.1:5", ("udpin", "127.0.0.1", 5)),
    ("udpout:0.0.0.0:14540", ("udpout", "127.0.0.1", 14540)), ("udp://:14540", ("udpin", "0.0.0.0", 14540)),
    ("tcpin:0.0.0.0:5760", ("tcpin", "0.0.0.0", 5760)), ("tcp:localhost:5760", ("tcp", "localhost", 5760)),
    ("/dev/ttyUSB0:57600", ("serial", "/dev/ttyUSB0", 57600)), ("serial:///dev/pts/3:921600", ("serial", "/dev/pts/3", 921600)),
    ("/dev/ttyACM0", ("serial", "/dev/ttyACM0", 57600)), ("ws:host:1", ("other", "ws:host:1", 57600)),
])
def test_url_forms(url, expected):
    assert parse_url(url) == expected


def test_bad_urls_are_clear_errors():
    with pytest.raises(TransportError, match="expected udpin:HOST:PORT"):
        parse_url("udpin:nowhere")
    with pytest.raises(TransportError, match="unsupported MAVLink URL"):
        open_transport("ws:host:1")


@pytest.mark.parametrize("url,words", [
    ("udpout:127.0.0.1:99999", r"port must be in \[1, 65535\] \(got 99999\)"),
    ("udpin:0.0.0.0:70000", r"port must be in \[0, 65535\] \(got 70000\)"),
    ("tcp:localhost:0", r"port must be in \[1, 65535\] \(got 0\)"),
    ("serial:/dev/ttyUSB0:0", "the baud rate must be positive"),
])
def test_a_port_or_baud_out_of_range_is_a_clear_error_before_any_socket(url, words):
    with pytest.raises(TransportError, match=words):
        parse_url(url)
    with pytest.raises(TransportError, match=words):
        open_transport(url)


def test_udp_both_ways_and_the_kernel_picks_the_port():
    server = open_transport("udpin:127.0.0.1:0")
    client = open_transport(f"udpout:127.0.0.1:{server.port}")
    try:
        assert server.port > 0 and server.datagram and client.datagram
        client.send(b"one")
        client.send(b"two")
        deadline = time.monotonic() + 2
        got = []
        while len(got) < 2 and time.monotonic() < deadline:
            got += server.recv_datagrams()
        assert got == [b"one", b"two"]
        server.send(b"back")  # to every client heard from
        assert client.recv_wait(2.0) == b"back"
        assert client.recv_nowait() is None
    finally:
        server.close()
        client.close()


def test_recv_wait_times_out_in_one_call_and_single_peer_answers_the_last_sender():
    a = UdpIn("127.0.0.1", 0, single_peer=True)
    b = open_transport(f"udpout:127.0.0.1:{a.port}")
    try:
        t0 = time.monotonic()
        assert a.recv_wait(0.05) is None
        assert 0.03 < time.monotonic() - t0 < 1.0
        b.send(b"hello")
        assert a.recv_wait(2.0) == b"hello"
        a.send(b"reply")
        assert b.recv_wait(2.0) == b"reply"
        assert a.recv_nowait() is None  # non-blocking reads still do not block
    finally:
        a.close()
        b.close()


def test_a_single_peer_udpout_hears_only_its_remote_and_survives_the_remote_going():
    remote = UdpIn("127.0.0.1", 0)
    stranger = UdpIn("127.0.0.1", 0)
    link = open_transport(f"udpout:127.0.0.1:{remote.port}", single_peer=True)
    try:
        link.send(b"up")
        assert remote.recv_wait(2.0) == b"up"
        remote.send(b"down")
        assert link.recv_wait(2.0) == b"down"
        stranger.sock.sendto(b"stray", ("127.0.0.1", link.port))
        remote.send(b"again")
        assert link.recv_wait(2.0) == b"again"  # the stray datagram never arrived
        assert link.recv_nowait() is None
        remote.close()
        link.send(b"into the void")  # the port unreachable that comes back is no data and no error
        assert link.recv_wait(0.1) is None
        link.send(b"and again")
        assert link.recv_nowait() is None
    finally:
        for t in (remote, stranger, link):
            t.close()


def test_spin_readable_busy_waits_a_bounded_time_and_sees_a_waiting_datagram():
    a = UdpIn("127.0.0.1", 0)
    b = open_transport(f"udpout:127.0.0.1:{a.port}")
    try:
        t0 = time.perf_counter()
        assert a.spin_readable(0.002) is False
        assert time.perf_counter() - t0 >= 0.002
        b.send(b"x")
        assert a.spin_readable(2.0) is True
        assert a.recv_nowait() == b"x"
    finally:
        a.close()
        b.close()


def test_tcp_server_takes_several_clients_and_a_client_notices_the_server_going():
    server = open_transport("tcpin:127.0.0.1:0")
    c1 = TcpClient("127.0.0.1", server.port)
    c2 = TcpClient("127.0.0.1", server.port)
    try:
        c1.send(b"a")
        c2.send(b"b")
        got, deadline = b"", time.monotonic() + 2
        while len(got) < 2 and time.monotonic() < deadline:
            got += server.recv()
        assert sorted(got) == [ord("a"), ord("b")]
        server.send(b"all")
        for c in (c1, c2):
            data, deadline = b"", time.monotonic() + 2
            while not data and time.monotonic() < deadline:
                data = c.recv()
            assert data == b"all"
        server.close()
        with pytest.raises(TransportError, match="closed by the peer"):
            deadline = time.monotonic() + 2
            while time.monotonic() < deadline:
                c1.recv()
                time.sleep(0.01)
    finally:
        c1.close()
        c2.close()


def test_a_client_that_cannot_connect_says_so_within_its_timeout():
    t0 = time.monotonic()
    with pytest.raises(TransportError, match="cannot connect"):
        TcpClient("127.0.0.1", 1, timeout_s=0.5)
    assert time.monotonic() - t0 < 3


def test_a_raw_pty_is_8_bit_clean_and_its_controlling_end_never_blocks():
    master, slave, device = open_raw_pty()
    try:
        assert device.startswith("/dev/") and os.ttyname(slave) == device
        assert not os.get_blocking(master)
        with pytest.raises(BlockingIOError):
            os.read(master, 1)  # nothing written yet: no wait
        frame = bytes(range(256)) + b"\r\n\x03\x04"  # CR, LF, ^C, ^D pass as bytes
        os.write(slave, frame)
        got = b""
        deadline = time.monotonic() + 5.0
        while len(got) < len(frame) and select.select([master], [], [], max(0.0, deadline - time.monotonic()))[0]:
            got += os.read(master, 4096)
        assert got == frame  # no echo, no CR/LF translation, no signals
    finally:
        os.close(master)
        os.close(slave)


def test_atomic_write_replaces_whole_files_and_leaves_no_temporaries(tmp_path):
    p = tmp_path / "sub" / "f.json"
    atomic_write(str(p), '{"a": 1}')
    atomic_write(str(p), b'{"a": 2}')
    assert p.read_text() == '{"a": 2}'
    assert os.listdir(p.parent) == ["f.json"]
    assert (p.stat().st_mode & 0o777) == 0o644
    key = tmp_path / "key"
    atomic_write(str(key), "secret", mode=0o600)
    assert (key.stat().st_mode & 0o777) == 0o600
