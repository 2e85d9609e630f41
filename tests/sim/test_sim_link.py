"""The HIL link URL: one parser for the sim's `--hil` check and for opening the transport."""

import pytest

from fcuemu.sim.link import HilUrl, HilUrlError, open_hil_transport, parse_hil_url


@pytest.mark.parametrize("url,parsed", [
    ("udp:127.0.0.1:4560", HilUrl("udp", host="127.0.0.1", port=4560)),
    ("udpin:0.0.0.0:0", HilUrl("udp", host="0.0.0.0", port=0)),
    ("udp:4561", HilUrl("udp", host="127.0.0.1", port=4561)),
    ("serial:/dev/ttyUSB0:57600", HilUrl("serial", device="/dev/ttyUSB0", baud=57600)),
    ("serial:/dev/ttyUSB0", HilUrl("serial", device="/dev/ttyUSB0", baud=921600)),
    ("pty", HilUrl("pty", baud=921600)),
    ("pty:115200", HilUrl("pty", baud=115200)),
])
def test_each_form_parses_to_its_parts(url, parsed):
    assert parse_hil_url(url) == parsed


@pytest.mark.parametrize("url,message", [
    ("tcp:127.0.0.1:4560", "'tcp:127.0.0.1:4560': use udp:HOST:PORT, serial:DEVICE:BAUD or pty[:BAUD]"),
    ("udp:127.0.0.1:70000", "'udp:127.0.0.1:70000': port must be in [0, 65535] (got 70000)"),
    ("udp:127.0.0.1:x", "'udp:127.0.0.1:x': port 'x' is not an integer"),
    ("serial:", "'serial:': device missing"),
    ("pty:0", "'pty:0': baud must be in [1, 100000000] (got 0)"),
])
def test_a_bad_url_names_its_field(url, message):
    with pytest.raises(HilUrlError) as e:
        parse_hil_url(url)
    assert str(e.value).startswith(message)


def test_the_parsed_url_opens_its_transport():
    offered = open_hil_transport("pty:115200")
    try:
        assert (offered.kind, offered.baud) == ("pty", 115200)
        line = open_hil_transport(f"serial:{offered.device}:115200")  # the firmware's end of the pty
        try:
            assert (line.kind, line.device, line.baud) == ("serial", offered.device, 115200)
            line.send(b"hil")
            assert _read(offered, 3) == b"hil"
        finally:
            line.close()
    finally:
        offered.close()
    udp = open_hil_transport("udp:127.0.0.1:0")
    try:
        assert udp.kind == "udpin" and udp.port > 0 and udp.single_peer
    finally:
        udp.close()


def _read(transport, n: int) -> bytes:
    import select

    data = b""
    while len(data) < n:
        r, _, _ = select.select([transport], [], [], 5.0)
        assert r, f"only {data!r} arrived"
        data += transport.recv()
    return data
