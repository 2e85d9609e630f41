"""sim process entry: `python -m fcuemu.sim` (or `fcuemu sim`). Argument parsing and wiring only."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time

from fcuemu.iolib import argtypes as at
from fcuemu.iolib.wire import HIL_BASE_PORT, MAX_INSTANCES

from .airframe import MOTOR_MODELS


def _hil_url(text: str) -> str:
    from .link import HilUrlError, parse_hil_url

    try:
        parse_hil_url(text)
    except HilUrlError as e:
        raise at.ArgumentTypeError(str(e)) from None
    return text


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--airframe", default="luukkonen", help="stock airframe name or a .toml file")
    p.add_argument("--instance", default="0", type=at.auto_or_int(0, MAX_INSTANCES - 1),
                   help=f"N (HIL port {HIL_BASE_PORT}+N) or 'auto' (first free N)")
    p.add_argument("--hil", default=None, type=_hil_url,
                   help="HIL link: udp:HOST:PORT (bound here; port 0 = kernel picks), serial:DEVICE:BAUD, or "
                   "pty[:BAUD] (a serial line offered here: the ready line names its device for the firmware); "
                   f"default udp:127.0.0.1:{HIL_BASE_PORT}+instance")
    p.add_argument("--sysid", type=at.int_range(1, 255), default=None, help="MAVLink system id (default 1 + instance)")
    p.add_argument("--seed", type=at.int_range(0, 2**63 - 1), default=0)
    p.add_argument("--home", type=at.lat_lon_alt, default="47.397742,8.545594,488.0", help="LAT,LON,ALT_AMSL_M")
    p.add_argument("--speed", type=at.non_negative, default=1.0, help="pace at F x wall clock; 0 = as fast as possible")
    p.add_argument("--realtime", action="store_true", help="free-running physics (no lockstep)")
    p.add_argument("--pair-token", type=at.int_range(0, 2**32 - 1), default=None,
                   help="UDP: adopt only a firmware whose HIL HEARTBEAT carries this custom_mode (the launcher "
                        "pairs its sim and fcu so)")
    p.add_argument("--peer-timeout", type=at.positive, default=1.0, help="wall seconds of fcu silence before exiting")
    p.add_argument("--connect-timeout", type=at.positive, default=30.0, help="wall seconds to wait for the fcu")
    p.add_argument("--duration", type=at.positive, default=None, help="stop after this many vehicle seconds")
    p.add_argument("--start-paused", action="store_true", help="wait for a run/step time-control command")
    p.add_argument("--log-dir", default=None, help="write sim_states.bin (per-step true state) here")
    p.add_argument("--snapshot-dir", default=None,
                   help="snapshot slots (shared with the fcu); default: a private directory per system id")
    p.add_argument("--no-noise", action="store_true", help="noise-free sensors")
    p.add_argument("--physics-dt-us", type=at.int_range(1, 4000), default=4000, help="physics step (a divisor of 4000)")
    p.add_argument("--wind", type=at.ned, default="0,0,0", help="constant wind N,E,D in m/s")
    p.add_argument("--gust-std", type=at.non_negative, default=0.0, help="gust standard deviation, m/s")
    p.add_argument("--gps-fix-delay", type=at.non_negative, default=0.0, help="seconds before GPS gets a 3D fix")
    p.add_argument("--truth-rate", type=at.number(0, 250), default=10.0,
                   help="HIL_STATE_QUATERNION rate, Hz (the fcu logs and relays it; --truth needs 250)")
    p.add_argument("--motor-model", choices=MOTOR_MODELS, default=None,
                   help="override the airframe's motor model (ideal: the rotor speed is the command)")
    p.add_argument("--init-pos", type=at.ned, default="0,0,0", help="initial position N,E,D m (D < 0: in the air, rotors "
                   "spinning at hover speed)")
    p.add_argument("--init-vel", type=at.ned, default="0,0,0", help="initial velocity N,E,D m/s")
    p.add_argument("--init-att", type=at.vector(("ROLL", "PITCH", "YAW")), default="0,0,0", help="initial attitude roll,pitch,yaw deg")
    p.add_argument("--init-rates", type=at.vector(("P", "Q", "R")), default="0,0,0", help="initial body rates p,q,r deg/s (FRD)")
    p.add_argument("--world", default=None, help="obstacles and the range sensor (sim/world.py): a .json / .toml "
                   "file or a JSON document ('{\"obstacles\": [...]}')")


def emit(event: dict) -> None:
    """A machine-readable status line for the launcher (everything else goes to stderr). A launcher
    that went away first (a closed pipe) is no error of ours: the line is dropped."""
    try:
        sys.stdout.write("@fcuemu " + json.dumps(event) + "\n")
        sys.stdout.flush()
    except (BrokenPipeError, ValueError):
        at.quiet_stdout()


def open_link(args):
    from .link import open_hil_transport, udp_server

    if args.instance != "auto":
        inst = int(args.instance)
        if args.hil:
            return open_hil_transport(args.hil), inst, None
        return udp_server("127.0.0.1", HIL_BASE_PORT + inst), inst, None
    for inst in range(MAX_INSTANCES):  # bind is the test: whoever binds HIL_BASE_PORT+N owns instance N
        try:
            claim = udp_server("127.0.0.1", HIL_BASE_PORT + inst)
        except OSError:
            continue
        if args.hil:  # a serial HIL link: keep the UDP port bound as the instance's claim
            return open_hil_transport(args.hil), inst, claim
        return claim, inst, None
    raise OSError(f"no free instance (ports {HIL_BASE_PORT}..{HIL_BASE_PORT + MAX_INSTANCES - 1} all taken)")


def _interrupt(*_):
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # once: a second SIGTERM must not cut the summary short
    raise KeyboardInterrupt()


def main(argv=None) -> int:
    p = at.Parser(prog="python -m fcuemu.sim", description="fcuemu physics process")
    add_arguments(p)
    args = p.parse_args(argv)
    try:
        return run(args)
    except KeyboardInterrupt:  # SIGTERM / Ctrl-C while setting up, before the loop
        return 0


def run(args) -> int:
    signal.signal(signal.SIGTERM, _interrupt)
    from .airframe import load_airframe, with_motor_model
    from .hilwire import STATE_LOG_COLUMNS
    from .link import SimLink
    from .plant import Plant, PlantConfig, initial_state_fields
    from fcuemu.iolib.steplog import StepLog

    lat, lon, alt = args.home
    wind = args.wind
    if 4000 % args.physics_dt_us:
        return at.fail("sim", f"--physics-dt-us {args.physics_dt_us} does not divide the 4000 us control period")
    pos, vel, att, rates = args.init_pos, args.init_vel, args.init_att, args.init_rates
    try:
        airframe = with_motor_model(load_airframe(args.airframe), args.motor_model)
    except (OSError, ValueError) as e:
        print(f"sim: {e}", file=sys.stderr)
        return 2
    world = None
    if args.world is not None:
        from .world import WorldError, load_world

        try:
            world = load_world(args.world)
        except WorldError as e:
            return at.fail("sim", str(e))
    cfg = PlantConfig(home_lat_deg=lat, home_lon_deg=lon, home_alt_m=alt, seed=args.seed,
                      noise=not args.no_noise, ground=True, wind_ned_m_s=wind, gust_std_m_s=args.gust_std,
                      physics_dt_us=args.physics_dt_us, gps_fix_delay_s=args.gps_fix_delay,
                      world=world or None, **initial_state_fields(pos, vel, att, rates))
    plant = Plant(airframe, cfg)
    try:
        transport, instance, _claim = open_link(args)
    except OSError as e:
        print(f"sim: {e}", file=sys.stderr)
        return 2
    sysid = args.sysid if args.sysid is not None else 1 + instance
    from fcuemu.iolib.snapshot import SnapshotError, default_snapshot_dir, ensure_snapshot_dir

    try:
        snapshot_dir = ensure_snapshot_dir(args.snapshot_dir or default_snapshot_dir(sysid))
    except (SnapshotError, OSError) as e:
        print(f"sim: --snapshot-dir: {e}", file=sys.stderr)
        return 2
    log = None
    if args.log_dir:
        os.makedirs(args.log_dir, exist_ok=True)
        log = StepLog(os.path.join(args.log_dir, "sim_states.bin"), STATE_LOG_COLUMNS,
                      {"airframe": airframe.name, "seed": args.seed, "home": [lat, lon, alt]},
                      on_error=lambda text: print(f"sim: log {text}", file=sys.stderr, flush=True))
    link = SimLink(plant, transport, sysid=sysid, speed=args.speed, lockstep=not args.realtime,
                   peer_timeout_s=args.peer_timeout, connect_timeout_s=args.connect_timeout,
                   truth_rate_hz=args.truth_rate, duration_s=args.duration, start_paused=args.start_paused,
                   log=log, pair_token=args.pair_token, snapshot_dir=snapshot_dir)
    wall0 = time.monotonic()
    try:  # from the ready line on, a stop ends with the summary
        emit({"event": "ready", "process": "sim", "instance": instance, "hil": transport.description,
              "device": transport.device if transport.kind == "pty" else None,  # the serial port offered to the fcu
              "port": transport.port, "sysid": sysid, "airframe": airframe.name, "pid": os.getpid()})
        rc = link.run()
    except KeyboardInterrupt:
        rc = 0
        link.exit_reason = "stopped by signal"
        if log is not None:
            log.close()
    summary = link.summary()
    summary["wall_time_s"] = round(time.monotonic() - wall0, 3)
    emit({"event": "summary", "process": "sim", "rc": rc, **summary})
    return rc


if __name__ == "__main__":
    sys.exit(main())
