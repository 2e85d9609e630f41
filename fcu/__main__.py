"""fcu process entry: `python -m fcuemu.fcu` (or `fcuemu fcu`). Argument parsing only."""

from __future__ import annotations

import argparse
import sys

from fcuemu.iolib import argtypes as at
from fcuemu.iolib.wire import API_BASE_PORT, GCS_PORT, HIL_BASE_PORT, MAX_INSTANCES


def mavlink_url(text: str, with_spec: bool = False) -> str:
    """An argparse type: a MAVLink URL the fcu can open, with a link spec after ';' when `with_spec`
    (mavlink/linkspec.py `check_endpoint`); a bad one is refused before anything starts."""
    from .mavlink.linkspec import check_endpoint

    try:
        check_endpoint(text, with_spec)
    except at.InputError as e:
        raise at.ArgumentTypeError(f"{text!r}: {e}") from None
    return text


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--instance", type=at.int_range(0, MAX_INSTANCES - 1), default=0, help=f"N: sysid 1+N, API link to {API_BASE_PORT}+N, HIL {HIL_BASE_PORT}+N")
    p.add_argument("--sysid", type=at.int_range(1, 255), default=None, help="MAVLink system id (default 1 + instance)")
    p.add_argument("--hil", default=None, type=mavlink_url, help=f"link to the sim: udpout:HOST:PORT (default 127.0.0.1:{HIL_BASE_PORT}+N) "
                   "or serial:DEVICE:BAUD")
    p.add_argument("--mavlink", action="append", default=[], metavar="URL[;SPEC]",
                   type=lambda text: mavlink_url(text, with_spec=True),
                   help="extra MAVLink endpoint (udpin:, udpout:, tcpin:, serial:DEV:BAUD); repeatable; a link "
                        "spec after ';' emulates a radio on it, e.g. 'udpin:0.0.0.0:14560;loss=0.2,latency=80ms'")
    p.add_argument("--gcs-url", default=None, metavar="URL", type=mavlink_url,
                   help=f"the GCS link's endpoint instead of udpout:127.0.0.1:{GCS_PORT} (e.g. serial:/dev/pts/3:57600)")
    p.add_argument("--gcs-link", default=None, metavar="SPEC",
                   help="emulate a radio on the GCS link: 'baud=57600,loss=0.1,burst=3,latency=80ms,jitter=20ms,"
                        "duplex=full' (keys: baud txbuf loss burst latency jitter corrupt ecc duplex radio rssi noise "
                        "down datarate trusted signing; preset 'sik'); see fcu/mavlink/README.md")
    p.add_argument("--api-link", default=None, metavar="SPEC", help=f"the same for the API link ({API_BASE_PORT}+N)")
    p.add_argument("--seed", type=at.int_range(0, 2**63 - 1), default=0, help="the vehicle's seed (link emulation's random draws)")
    p.add_argument("--signing-key", default=None, metavar="KEY",
                   help="MAVLink 2 signing key: 64 hex digits or a passphrase (SHA-256); signing on at start")
    p.add_argument("--signing-file", default=None, metavar="FILE",
                   help="where the signing key and timestamp persist (default: next to --params, "
                        "NAME.signing.json)")
    p.add_argument("--no-api-link", action="store_true", help=f"do not stream to 127.0.0.1:{API_BASE_PORT}+N")
    p.add_argument("--no-gcs-link", action="store_true", help=f"do not stream to 127.0.0.1:{GCS_PORT}")
    p.add_argument("--params", default=None, metavar="FILE",
                   help="load parameters from FILE and save every change to it atomically")
    p.add_argument("--defaults", default=None, metavar="FILE",
                   help="airframe defaults (JSON name -> value), below --params in precedence")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="set a parameter at start")
    p.add_argument("--airframe-name", default="custom", help="name reported to clients")
    p.add_argument("--log-dir", default=None, help="write fcu.tlog and fcu_steps.bin here")
    p.add_argument("--snapshot-dir", default=None, metavar="DIR",
                   help="snapshot slots (shared with the sim); default: a private directory per system id")
    p.add_argument("--state-dir", default=None, metavar="DIR", type=lambda text: None if text == "none" else text,
                   help="the vehicle's state folder (PX4's rootfs): parameters (unless --params), ULog flight logs, "
                        "the FTP root; kept across restarts (fcu/storage.py); none (the default): no state folder, "
                        "as for `fcuemu sitl --state-dir none`")
    p.add_argument("--realtime", action="store_true", help="monotonic-deadline loop (no lockstep)")
    p.add_argument("--peer-timeout", type=at.positive, default=1.0, help="wall seconds of sim silence before failing safe")
    p.add_argument("--rt-priority", type=at.int_range(0, 99), default=50,
                   help="--realtime: SCHED_FIFO priority of the loop when allowed (0 = normal scheduling)")
    p.add_argument("--pair-token", type=at.int_range(0, 2**32 - 1), default=0,
                   help="sent as custom_mode of the HIL HEARTBEAT: the launcher pairs its sim and fcu so")
    p.add_argument("--hil-connect-timeout", type=at.positive, default=30.0,
                   help="wall seconds to wait for the simulator's first datagram (it may start after us)")
    p.add_argument("--truth", action="store_true", help="DEBUG ONLY: control on the sim's ground truth")
    p.add_argument("--utc-start", type=at.number(0, 2**40), default=1767225600.0,
                   help="unix time at vehicle time 0 (default 2026-01-01, fixed for determinism)")


def run(args) -> int:
    from .process import run as run_process

    return run_process(args)


def main(argv=None) -> int:
    p = at.Parser(prog="python -m fcuemu.fcu", description="fcuemu firmware process")
    add_arguments(p)
    args = p.parse_args(argv)
    try:
        return run(args)
    except KeyboardInterrupt:  # before the loop took over the signals
        return 130


if __name__ == "__main__":
    sys.exit(main())
