"""Everything a vehicle description names, checked before any process starts.

`check_spec(spec)` raises InputError (one line, naming the option or the file and what is
allowed) for a value out of range, an airframe that does not load, a parameter file or a
`--set` the firmware would refuse, a link spec or endpoint URL that does not parse, an empty
signing key, an unreadable signing file, or a log directory that cannot be written. It runs
in `start_vehicle`, so `fcuemu sitl`, `pil`, `campaign`, `bench` and SimVehicle all refuse a
bad vehicle before they spawn anything, instead of a child dying with its own message.
"""

from __future__ import annotations

import os

from fcuemu.iolib.argtypes import InputError, in_range
from fcuemu.iolib.wire import MAX_INSTANCES


def _range(option: str, value, lo=None, hi=None, lo_open: bool = False) -> None:
    bad = in_range(float(value), lo, hi, lo_open)
    if bad:
        raise InputError(f"{option}: must be {bad} (got {value!r})")


def writable_dir(option: str, path: str) -> None:
    """`path` is a directory we can write in (made if missing, as the processes would make it)."""
    import tempfile

    try:
        os.makedirs(path, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as e:
        raise InputError(f"{option}: cannot write in {path!r}: {e.strerror or e}") from None


def check_numbers(spec) -> None:
    inst = str(spec.instance)
    if inst != "auto":
        try:
            n = int(inst)
        except ValueError:
            raise InputError(f"--instance: 'auto' or an integer in [0, {MAX_INSTANCES - 1}] (got {inst!r})") from None
        _range("--instance", n, 0, MAX_INSTANCES - 1)
    _range("--speed", spec.speed, 0)
    _range("--peer-timeout", spec.peer_timeout_s, 0, lo_open=True)
    if spec.duration_s is not None:
        _range("--duration", spec.duration_s, 0, lo_open=True)
    for name, v, lo, hi in zip(("LAT", "LON", "ALT"), spec.home, (-90, -180, -1000), (90, 180, 100_000)):
        _range(f"--home {name}", v, lo, hi)
    if len(spec.home) != 3 or len(spec.wind_ned_m_s) != 3:
        raise InputError("--home and --wind take three numbers")
    for name, v in zip("NED", spec.wind_ned_m_s):
        _range(f"--wind {name}", v)
    _range("--gust-std", spec.gust_std_m_s, 0)
    if spec.link not in ("udp", "serial"):
        raise InputError(f"--link: {spec.link!r} is not udp or serial")
    _range("--baud", spec.baud, 1)
    if spec.gcs_serial_baud is not None:
        _range("--gcs-serial", spec.gcs_serial_baud, 1)
    if 4000 % int(spec.physics_dt_us) or spec.physics_dt_us <= 0:
        raise InputError(f"physics step {spec.physics_dt_us} us does not divide the 4000 us control period")


def check_params(spec) -> None:
    from fcuemu.fcu.params.registry import all_definitions, read_param_file
    from fcuemu.iolib.schema import SchemaError

    from .scenario.schema import check_params as check_values

    defs = all_definitions()
    if spec.params_file:
        if os.path.exists(spec.params_file):
            read_param_file(spec.params_file, defs)  # ParamError (an InputError) names the file and the entry
        else:
            writable_dir("--params", os.path.dirname(spec.params_file) or ".")
    try:
        check_values(dict(spec.param_set), "--set")
    except SchemaError as e:
        raise InputError(str(e).replace("--set.", "--set ", 1)) from None


def check_links(spec) -> None:
    from fcuemu.fcu.mavlink.linkspec import check_endpoint, parse_link_spec

    for option, text in (("--gcs-link", spec.gcs_link_spec), ("--api-link", spec.api_link_spec)):
        try:
            parse_link_spec(text)
        except InputError as e:
            raise InputError(f"{option}: {e}") from None
    for url in spec.mavlink:
        try:
            check_endpoint(url)
        except InputError as e:
            raise InputError(f"--mavlink {url!r}: {e}") from None
    path = spec.signing_file or (os.path.splitext(spec.params_file)[0] + ".signing.json" if spec.params_file else None)
    if spec.signing_key is None and not (path and os.path.exists(path)):
        return
    from fcuemu.fcu.mavlink.signing import VehicleSigning, key_from_text  # (the MAVLink dialect: only when asked)

    if spec.signing_key is not None:
        key_from_text(spec.signing_key)  # SigningError for an empty key
    if path and os.path.exists(path):
        VehicleSigning(path)  # SigningError names the file


def check_spec(spec) -> None:
    """InputError at the first problem of a VehicleSpec; nothing is started or written."""
    from fcuemu.sim.airframe import load_airframe

    check_numbers(spec)
    load_airframe(spec.airframe)  # AirframeError names the file and the field
    check_params(spec)
    check_links(spec)
    if spec.world:
        from fcuemu.sim.world import parse_world

        parse_world(spec.world, "world")  # WorldError names the key
    if spec.log_dir:
        writable_dir("--log-dir", spec.log_dir)
