"""`fcuemu view`: a flight in 3D with time-synced plots, from a log or live over MAVLink.

    fcuemu view LOGDIR                    # a --log-dir of fcuemu sitl / pil, or a .tlog
    fcuemu view LOGDIR --snapshot OUT.png [--at T]
    fcuemu view --connect udpin:0.0.0.0:14550 [--web] [--save FILE.rrd]
    fcuemu sitl --view                    # the vehicle it starts, live

Everything is checked before anything starts: a bad log, a bad option or a missing viewer
package is one line on stderr and exit status 2. The live view exits with status 1 when its
vehicle goes silent.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time

EXIT_USAGE, EXIT_LOST = 2, 1
PROG = "fcuemu view"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", nargs="?", default=None, metavar="LOG", help="a --log-dir of fcuemu sitl / pil, or a .tlog")
    p.add_argument("--connect", default=None, metavar="URL",
                   help="live from MAVLink: udpin:HOST:PORT (listen, as a ground station), udpout:HOST:PORT, "
                        "tcp:HOST:PORT, a serial device; MAVSDK-style udpin://HOST:PORT too")
    p.add_argument("--sysid", type=int, default=None, help="live: the vehicle to follow (default: the first heard)")
    p.add_argument("--airframe", default=None, help="live: the plant airframe to draw (default: a generic quad X)")
    p.add_argument("--snapshot", default=None, metavar="OUT.png",
                   help="render the scene and the plots headless to a PNG (needs no viewer) and exit")
    p.add_argument("--at", type=float, default=None, metavar="T",
                   help="--snapshot at vehicle time T s (default: the end)")
    p.add_argument("--web", action="store_true", help="serve the viewer to a browser instead of opening a window")
    p.add_argument("--port", type=int, default=9090, help="--web: the web viewer's port")
    p.add_argument("--no-browser", action="store_true", help="--web: do not open a browser")
    p.add_argument("--save", default=None, metavar="FILE.rrd", help="write a Rerun recording instead of showing it")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="live: stop after S wall seconds (with --snapshot: the picture of what came)")
    p.add_argument("--fps", type=float, default=20.0, help="live: frames drawn per wall second")
    p.add_argument("--wait", type=float, default=15.0, metavar="S", help="live: wall seconds to wait for the vehicle")


def _fail(text: str) -> int:
    print(f"{PROG}: {text}", file=sys.stderr)
    return EXIT_USAGE


def _check(args) -> str | None:
    """The first thing wrong with the arguments, or None."""
    if (args.log is None) == (args.connect is None):
        return "give a log (a --log-dir or a .tlog) or --connect URL, not both or neither"
    if args.at is not None and args.snapshot is None:
        return "--at needs --snapshot"
    if args.snapshot is not None:
        if not args.snapshot.endswith(".png"):
            return f"--snapshot {args.snapshot}: the file name must end in .png"
        parent = os.path.dirname(os.path.abspath(args.snapshot))
        if not os.path.isdir(parent):
            return f"--snapshot {args.snapshot}: no directory {parent}"
        if args.connect and args.duration is None:
            return "--snapshot with --connect needs --duration S (how long to watch)"
    if args.save is not None and not os.path.isdir(os.path.dirname(os.path.abspath(args.save))):
        return f"--save {args.save}: no directory {os.path.dirname(os.path.abspath(args.save))}"
    if args.save is not None and args.web:
        return "--save and --web exclude each other"
    if args.fps <= 0 or args.fps > 240:
        return f"--fps {args.fps:g}: must be in (0, 240]"
    if args.duration is not None and args.duration <= 0:
        return f"--duration {args.duration:g}: must be positive"
    if not 0 <= args.port < 65536:
        return f"--port {args.port}: not a port"
    if args.airframe is not None:
        from fcuemu.sim.airframe import load_airframe

        try:
            load_airframe(args.airframe)
        except (OSError, ValueError) as e:
            return f"--airframe {args.airframe}: {e}"
    return None


def _recording(args, rr):
    """A Rerun recording going where the options say (a file, a web viewer, a native window)."""
    from .rerun_view import blueprint

    rec = rr.RecordingStream("fcuemu", recording_id=None)
    bp = blueprint()
    if args.save:
        rec.save(args.save, default_blueprint=bp)
    elif args.web:
        uri = rec.serve_grpc(grpc_port=0, default_blueprint=bp)
        rr.serve_web_viewer(web_port=args.port, open_browser=not args.no_browser, connect_to=uri)
        print(f"{PROG}: the viewer is at http://127.0.0.1:{args.port}/?url={uri}   (Ctrl-C to stop)", flush=True)
    else:
        rr.spawn(executable_path=_viewer_binary(), recording=rec, default_blueprint=bp)
    return rec


def _viewer_binary() -> str | None:
    """The viewer shipped in the rerun-sdk wheel (a venv's bin/ need not be on PATH); None: search PATH."""
    import importlib.util

    spec = importlib.util.find_spec("rerun_cli")
    for folder in (spec.submodule_search_locations or []) if spec else []:
        path = os.path.join(folder, "rerun")
        if os.access(path, os.X_OK):
            return path
    return None


def _no_display(args) -> bool:
    return (not args.save and not args.web and sys.platform.startswith("linux")
            and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"))


def run(args) -> int:
    problem = _check(args)
    if problem:
        return _fail(problem)
    rr = None
    if args.snapshot is None:
        from .rerun_view import ViewerMissing, import_rerun

        try:
            rr, _ = import_rerun()
        except ViewerMissing as e:
            return _fail(str(e))
        if _no_display(args):
            return _fail("no display for the viewer window: use --web (a browser), --save FILE.rrd "
                         "or --snapshot OUT.png")
    flight = None
    if args.log is not None:
        from .flight import ViewInputError
        from .logdir import load

        try:
            flight = load(args.log)
            flight.t_range_s()
        except ViewInputError as e:
            return _fail(str(e))
    if flight is not None:
        return _from_log(args, rr, flight)
    return _live(args, rr)


def _from_log(args, rr, flight) -> int:
    t0, t1 = flight.t_range_s()
    if args.snapshot:
        if args.at is not None and not t0 <= args.at <= t1:
            return _fail(f"--at {args.at:g}: outside the flight ({t0:g} .. {t1:g} s)")
        from .snapshot import render

        info = render(flight, args.snapshot, args.at)
        print(f"{PROG}: {args.snapshot} at t = {info['t_s']:.2f} s")
        return 0
    from .rerun_view import replay

    try:
        rec = _recording(args, rr)
    except Exception as e:  # a port in use, a viewer that cannot start: Rerun's own words
        return _fail(f"cannot start the viewer: {e}")
    replay(rec, flight)
    rec.flush()
    if args.save:
        rec.disconnect()
        print(f"{PROG}: {args.save} ({t1 - t0:.1f} s of flight); open it with `rerun {args.save}`")
        return 0
    if args.web:
        _wait_for_signal(None)
    return 0


def _wait_for_signal(duration_s: float | None, tick=None, period_s: float = 0.5) -> str | None:
    """Sleep until Ctrl-C / SIGTERM or the duration; `tick()` each period may return a reason to stop."""
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append("SIGTERM"))
    end = None if duration_s is None else time.monotonic() + duration_s
    next_tick = time.monotonic()
    try:
        while not stop and (end is None or time.monotonic() < end):
            if tick is not None:
                reason = tick()
                if reason:
                    return reason
            next_tick = max(next_tick + period_s, time.monotonic())  # a fixed rate; a slow frame is not made up
            wake = next_tick if end is None else min(next_tick, end)
            time.sleep(max(0.0, wake - time.monotonic()))
    except KeyboardInterrupt:
        pass
    return None


def _live(args, rr) -> int:
    from .live import LiveLink
    from .logdir import rotors_of

    try:
        link = LiveLink(args.connect, args.sysid).start()
    except Exception as e:  # pymavlink raises anything from OSError to ValueError on a bad URL
        return _fail(f"--connect {args.connect}: {e}")
    try:
        if not link.wait_vehicle(args.wait):
            print(f"{PROG}: no vehicle position heard on {args.connect} within {args.wait:g} s"
                  + (f" ({link.error})" if link.error else ""), file=sys.stderr)
            return EXIT_LOST
        print(f"{PROG}: following vehicle {link.decoder.sysid} on {args.connect}", flush=True)
        rotors = rotors_of(args.airframe)
        if args.snapshot:
            reason = _wait_for_signal(args.duration, link.lost)
            return _live_snapshot(args, link, rotors, reason)
        from .rerun_view import LivePublisher

        try:
            rec = _recording(args, rr)
        except Exception as e:
            return _fail(f"cannot start the viewer: {e}")
        pub = LivePublisher(rec, link, rotors, args.airframe)
        reason = _wait_for_signal(args.duration, lambda: pub.frame() and None or link.lost(), 1.0 / args.fps)
        rec.flush()
        if args.save:
            rec.disconnect()
        if reason:
            print(f"{PROG}: {reason}", file=sys.stderr)
            return EXIT_LOST
        return 0
    finally:
        link.close()


def _live_snapshot(args, link, rotors, reason) -> int:
    from .snapshot import render

    flight = link.decoder.flight(args.connect)
    flight.rotors, flight.airframe = rotors, args.airframe
    info = render(flight, args.snapshot, None)
    print(f"{PROG}: {args.snapshot} at t = {info['t_s']:.2f} s")
    if reason:
        print(f"{PROG}: {reason}", file=sys.stderr)
        return EXIT_LOST
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog=PROG, description="a flight in 3D with time-synced plots")
    add_arguments(p)
    return run(p.parse_args(argv))
