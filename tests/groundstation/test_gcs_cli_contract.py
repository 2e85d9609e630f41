"""The CLI's promises: usage errors exit 64 (2 means 'no vehicle'), --json anywhere, README documents codes."""

import os
import re

import pytest

from fcuemu.groundstation import cli

README = os.path.join(os.path.dirname(__file__), "..", "..", "groundstation", "README.md")


def test_gcs_usage_errors_exit_64(capsys):
    assert cli.main(["nosuchcommand"]) == cli.EXIT_USAGE
    assert cli.main(["takeoff", "high"]) == cli.EXIT_USAGE
    assert cli.main(["mission"]) == cli.EXIT_USAGE
    assert "invalid" in capsys.readouterr().err


def test_gcs_json_before_or_after_the_command():
    p = cli.build_parser()
    assert p.parse_args(["--json", "status"]).json is True
    assert p.parse_args(["status", "--json"]).json is True
    assert p.parse_args(["mission", "status", "--json"]).json is True
    assert p.parse_args(["status"]).json is False


def test_gcs_every_command_in_the_tree_parses():
    p = cli.build_parser()
    for cmd, subs in cli.COMMAND_TREE.items():
        for sub in subs or [None]:
            argv = [cmd] + ([sub] if sub else [])
            try:
                p.parse_args(argv + ["--help"])
            except SystemExit:
                pass


def test_gcs_readme_documents_every_exit_code_and_command():
    text = open(README, encoding="utf-8").read()
    codes = {v for k, v in vars(cli).items() if k.startswith("EXIT_")}
    for code in codes:
        assert re.search(rf"^\|\s*`?{code}`?\s*\|", text, re.M), f"exit code {code} not in README's table"
    for cmd in cli.COMMAND_TREE:
        assert f"`gcs {cmd}" in text or f"`{cmd}" in text, f"command {cmd} not documented"


@pytest.mark.parametrize("url,kind", [
    ("udpin:0.0.0.0:14550", "udpin"), ("udpout:127.0.0.1:14540", "udpout"), ("udp://:14540", "udpin"),
    ("tcp:127.0.0.1:5760", "tcp"), ("tcpin:0.0.0.0:5760", "tcpin"), ("/dev/ttyUSB0:57600", "serial"),
    ("serial:/dev/ttyACM0:115200", "serial"), ("serial:///dev/ttyS1:921600", "serial"), ("/dev/ttyUSB1", "serial"),
    ("udpbcast:255.255.255.255:14550", "mavutil"),
])
def test_gcs_connection_urls(url, kind):
    from fcuemu.groundstation.link.transport import parse_url

    assert parse_url(url)[0] == kind
    if kind == "serial":
        dev, baud = parse_url(url)[1:]
        assert dev.startswith("/dev/") and baud in (57600, 115200, 921600)


def test_gcs_bad_url_is_a_clear_error():
    from fcuemu.groundstation.link.transport import TransportError, parse_url

    with pytest.raises(TransportError, match="unsupported connection"):
        parse_url("http://example.com")
    assert cli.main(["--connect", "bogus:1:2", "status"]) == cli.EXIT_NO_VEHICLE
