"""`fcuemu sitl`: a simulated vehicle (sim + fcu processes) ready for mavsdk and gcs.

Prints where to connect, then runs until Ctrl-C / SIGTERM, `--duration` vehicle
seconds, or a child process dies (exit status 3, naming it). With `--scenario`
it flies a built-in (or TOML) scenario with no client and exits with the
scenario's verdict. At the end it prints a summary: vehicle time, wall time,
real-time factor, and the fcu's per-task execution profile with overruns.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time

from fcuemu.iolib import argtypes as at
from fcuemu.iolib.args import parse_assignments
from fcuemu.iolib.wire import API_BASE_PORT, GCS_PORT, MAX_INSTANCES

from .airframes import airframe_arg
from .launcher import EXIT_CHILD_DIED, LaunchError, ProcessGroup
from .vehicle_spec import DEFAULT_HOME, VehicleSpec, start_vehicle


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--instance", default="0", type=at.auto_or_int(0, MAX_INSTANCES - 1),
                   help="N (ports + N, sysid 1 + N) or 'auto'")
    p.add_argument("--airframe", default="luukkonen", type=airframe_arg,
                   help="seed000, seed001, luukkonen, seed003, or a .toml file")
    p.add_argument("--speed", type=at.non_negative, default=1.0, help="F x real time; 0 = as fast as possible")
    p.add_argument("--link", choices=("udp", "serial"), default="udp", help="fcu <-> sim link")
    p.add_argument("--baud", type=at.positive_int, default=921600, help="serial link baud rate")
    p.add_argument("--home", type=at.lat_lon_alt, default=",".join(str(v) for v in DEFAULT_HOME),
                   help="LAT,LON,ALT_AMSL_M")
    p.add_argument("--seed", type=at.int_range(0, 2**63 - 1), default=0)
    p.add_argument("--log-dir", default=None, help="write fcu.tlog, fcu_steps.bin, sim_states.bin here")
    p.add_argument("--duration", type=at.positive, default=None, help="vehicle seconds, then stop with a summary")
    p.add_argument("--scenario", default=None, help="fly a built-in scenario (hover, step-z, ...) or a TOML file")
    p.add_argument("--params", default=None, metavar="FILE", help="persistent parameter file (default: the state folder's)")
    p.add_argument("--state-dir", default=None, metavar="DIR",
                   help="the vehicle's state folder: parameters, ULog flight logs, the FTP root, kept across runs "
                        "as PX4 SITL's rootfs (default ~/.local/state/fcuemu/instance-N; 'none': nothing kept; "
                        "a --scenario run keeps nothing unless given)")
    p.add_argument("--clean", action="store_true", help="start as a new vehicle: remove the state folder first")
    p.add_argument("--snapshot-dir", default=None, metavar="DIR",
                   help="snapshot slots (gcs snapshot, COMMAND 31013); default: private, per system id")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="set a parameter at start")
    p.add_argument("--mavlink", action="append", default=[], metavar="URL", help="extra fcu MAVLink endpoint")
    p.add_argument("--realtime", action="store_true", help="free-running physics and a real-time fcu loop")
    p.add_argument("--no-noise", action="store_true", help="noise-free sensors")
    p.add_argument("--world", default=None, metavar="WORLD",
                   help="obstacles and a range sensor: a .json / .toml world file (sim/world.py), a JSON document, "
                        "or a scenario whose [[obstacles]] / [range_sensor] to take (e.g. seed002-avoidance)")
    p.add_argument("--wind", type=at.ned, default="0,0,0", help="constant wind N,E,D m/s")
    p.add_argument("--gust-std", type=at.non_negative, default=0.0, help="gust standard deviation m/s")
    p.add_argument("--slow-start", action="store_true", help="model a realistic PX4-like start (GPS, EKF)")
    p.add_argument("--peer-timeout", type=at.positive, default=1.0, help="wall seconds before a silent peer is lost")
    p.add_argument("--truth", action="store_true", help="DEBUG: fly on ground truth instead of the estimator")
    p.add_argument("--gcs-link", default=None, metavar="SPEC", type=link_spec_arg,
                   help="emulate a telemetry radio on the GCS link, e.g. 'baud=57600,loss=0.1,burst=3,latency=80ms,"
                        "jitter=20ms' or 'sik' (fcu/mavlink/README.md)")
    p.add_argument("--api-link", default=None, metavar="SPEC", type=link_spec_arg,
                   help=f"the same for the API link ({API_BASE_PORT}+N)")
    p.add_argument("--gcs-serial", type=at.positive_int, default=None, metavar="BAUD",
                   help="the GCS link over a virtual serial port at BAUD (a radio at that rate); prints the device")
    p.add_argument("--signing-key", default=None, metavar="KEY",
                   help="MAVLink 2 signing on from the start: 64 hex digits or a passphrase")
    p.add_argument("--view", nargs="?", const="window", choices=("window", "web"), default=None,
                   help="open the 3D viewer (fcuemu view) on this vehicle: a window, or 'web' for a browser")


def link_spec_arg(text: str) -> str:
    from fcuemu.fcu.mavlink.linkspec import LinkSpecError, parse_link_spec

    try:
        parse_link_spec(text)
    except LinkSpecError as e:
        raise at.ArgumentTypeError(str(e)) from None
    return text


def spec_from_args(args) -> VehicleSpec:
    try:
        params = parse_assignments(args.set, "--set")
    except ValueError as e:
        raise at.InputError(str(e)) from None
    if args.slow_start:
        params.setdefault("COM_FAST_START", 0)
    state_dir = args.state_dir
    if state_dir is None and not args.scenario:
        from fcuemu.fcu.storage import default_state_dir

        state_dir = default_state_dir("{instance}")
    if state_dir == "none":
        state_dir = None
    elif state_dir and os.path.exists(state_dir.replace("{instance}", "0")) and \
            not os.path.isdir(state_dir.replace("{instance}", "0")):
        raise at.InputError(f"--state-dir {state_dir}: not a directory")
    if args.snapshot_dir:
        from fcuemu.iolib.snapshot import SnapshotError, ensure_snapshot_dir

        try:
            ensure_snapshot_dir(args.snapshot_dir)
        except (SnapshotError, OSError) as e:
            raise at.InputError(f"--snapshot-dir {args.snapshot_dir}: {e}") from None
    world = world_doc(args.world) if args.world else None
    return VehicleSpec(airframe=args.airframe, instance=args.instance, seed=args.seed, speed=args.speed, world=world,
                       link=args.link, baud=args.baud, home=args.home, log_dir=args.log_dir, duration_s=args.duration,
                       params_file=args.params, param_set=params, mavlink=list(args.mavlink),
                       realtime=args.realtime, noise=not args.no_noise, wind_ned_m_s=args.wind,
                       gust_std_m_s=args.gust_std, truth=args.truth, peer_timeout_s=args.peer_timeout,
                       gps_fix_delay_s=8.0 if args.slow_start else 0.0, gcs_link_spec=args.gcs_link,
                       api_link_spec=args.api_link, gcs_serial_baud=args.gcs_serial, signing_key=args.signing_key,
                       state_dir=state_dir, clean_state=args.clean, snapshot_dir=args.snapshot_dir)


def world_doc(text: str) -> dict:
    """--world: a world document (checked), from a JSON document or file, a TOML world file, or a scenario's keys."""
    from fcuemu.sim.world import WorldError, load_world

    from .scenario.format import ScenarioError, load

    try:
        if text.lstrip().startswith("{") or text.endswith(".json"):
            return load_world(text).to_doc()
        try:
            doc = load(text).world_doc()
        except ScenarioError:
            if text.endswith(".toml") and os.path.isfile(text):
                return load_world(text).to_doc()
            raise
    except WorldError as e:
        raise at.InputError(str(e)) from None
    except ScenarioError as e:
        raise at.InputError(f"--world {text}: {e}") from None
    if not doc:
        raise at.InputError(f"--world {text}: the scenario has no [[obstacles]] or [range_sensor]")
    return doc


def print_connect_info(v) -> None:
    i = v.instance
    print(f"fcuemu: vehicle sysid {v.sysid} ({v.spec.airframe}) ready, instance {i}, "
          f"{'lockstep' if not v.spec.realtime else 'real time'} at speed {v.spec.speed:g}", flush=True)
    print(f"  mavsdk:  udpin://0.0.0.0:{API_BASE_PORT + i}   (the vehicle sends to 127.0.0.1:{API_BASE_PORT + i})")
    if v.gcs_device:
        baud = v.spec.gcs_serial_baud
        print(f"  gcs:     gcs --connect {v.gcs_device}:{baud} status   (serial; mavsdk: serial://{v.gcs_device}:{baud},"
              f" MAVProxy: --master {v.gcs_device} --baudrate {baud})")
    elif v.spec.gcs_link:
        print(f"  gcs:     gcs status               (listens on udpin:0.0.0.0:{GCS_PORT})")
    for name in ("api", "gcs"):
        link = v.fcu_ready["links"].get(name)
        if link and ";" in link["url"]:
            print(f"  {name} link emulated: {link['url'].split(';', 1)[1]}")
    for name, link in v.fcu_ready["links"].items():
        if name.startswith("extra"):
            print(f"  extra:   {link['url']}")
    print(f"  sim:     {v.sim_ready['hil']}", flush=True)
    if v.spec.state_dir:
        from .vehicle_spec import state_dir_of

        print(f"  state:   {state_dir_of(v.spec, i)}   (parameters, flight logs; --clean for a new vehicle)",
              flush=True)


def print_summary(group: ProcessGroup, wall_s: float) -> None:
    fcu = group.children.get("fcu")
    s = fcu.summary if fcu else None
    if not s:
        print(f"fcuemu: wall time {wall_s:.2f} s (no fcu summary)")
        return
    sim_s = s.get("sim_time_s", 0.0)
    print(f"fcuemu: vehicle time {sim_s:.2f} s, wall time {s.get('wall_time_s', wall_s):.2f} s, "
          f"real-time factor {s.get('rtf', 0):.1f}x")
    tasks = s.get("tasks") or {}
    if tasks:
        print(f"  {'task':<12}{'rate':>6}{'mean us':>9}{'p99 us':>8}{'max us':>9}{'budget':>8}{'overruns':>10}")
        for name, t in tasks.items():
            print(f"  {name:<12}{t['rate_hz']:>6g}{t['mean_us']:>9.1f}{t['p99_us']:>8.1f}{t['max_us']:>9.1f}"
                  f"{t['budget_us']:>8}{t['overruns']:>10}")


def run(args) -> int:
    from .preflight import check_spec

    spec = spec_from_args(args)
    check_spec(spec)  # every file and value, before anything starts (InputError: one line, status 2)
    view_link = None
    if args.view:
        from .view import attach

        problem = "a scenario runs without a viewer: view its --log-dir" if args.scenario else attach.check(args.view)
        if problem:
            print(f"fcuemu sitl: --view: {problem}", file=sys.stderr)
            return 2
        view_link = attach.add_endpoint(spec)
    if args.scenario:
        from .scenario.sitl import fly

        if "--instance" not in sys.argv:
            spec.instance = "auto"  # a scenario needs no fixed ports: never collide with a running vehicle
        return fly(spec, args.scenario, seed_given="--seed" in sys.argv, airframe_given="--airframe" in sys.argv,
                   duration_s=args.duration)
    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append("SIGTERM"))
    wall0 = time.monotonic()
    group = ProcessGroup()
    rc = 0
    try:
        try:
            v = start_vehicle(spec, group)
        except LaunchError as e:
            print(f"fcuemu sitl: {e}", file=sys.stderr)
            return EXIT_CHILD_DIED
        print_connect_info(v)
        if view_link:
            attach.start(group, v, view_link, args.view)
        while not stopping:
            name = group.wait_any_exit(0.2)
            if name is None:
                continue
            child = group.children[name]
            status = child.proc.returncode
            if name == "view":
                print(f"fcuemu sitl: the viewer exited (status {status}); the vehicle runs on", file=sys.stderr)
                continue
            if name == "sim" and status == 0 and spec.duration_s is not None:
                break  # the duration ran out
            print(f"fcuemu sitl: {name} exited unexpectedly (status {status})", file=sys.stderr)
            rc = EXIT_CHILD_DIED
            break
    except KeyboardInterrupt:
        pass
    finally:
        group.stop()
        for child in group.children.values():
            child.proc.wait()
        time.sleep(0.05)  # let the reader threads take the summary lines
        print_summary(group, time.monotonic() - wall0)
    return rc
