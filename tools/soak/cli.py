"""`fcuemu soak`: fault and fuzz figures against running vehicles, written to RELIABILITY.md.

    fcuemu soak                      # the full soak (10^6 fuzzed frames per port, ...), tens of minutes
    fcuemu soak --quick              # every part, small: a minute or so (what the test suite runs)
    fcuemu soak --only fuzz,signing  # some parts: fuzz, flood, faults, writes, disk, signing

Parts: fuzz (tools/soak/traffic.py: each MAVLink port, with the hover error and overruns during
it), flood (valid messages at --flood-rate), faults (kill -9 / SIGSTOP of each process,
tools/soak/faults.py), writes (parameters, keys, missions, logs interrupted by kill -9,
tools/soak/writes.py), disk (the same on a full disk, tools/soak/fulldisk.py), signing (forged
commands, tools/soak/forgery.py). Exit status 0 when every requirement held, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import sys
import time

from fcuemu.iolib import argtypes as at

PARTS = ("fuzz", "flood", "faults", "writes", "disk", "signing")
FULL = {"frames": 1_000_000, "flood_rate": 20_000.0, "flood_seconds": 20.0, "calm_seconds": 20.0, "cycles": 5,
        "write_cycles": 10, "forged": 100_000}
QUICK = {"frames": 2_000, "flood_rate": 20_000.0, "flood_seconds": 0.5, "calm_seconds": 0.5, "cycles": 1,
         "write_cycles": 1, "forged": 600}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="every part, small (about a minute): what the tests run")
    p.add_argument("--only", type=at.one_of_list(PARTS, "part"), default=None,
                   help="comma-separated parts: " + ", ".join(PARTS))
    p.add_argument("--frames", type=at.positive_int, default=None, help="fuzzed frames per port (full: 10^6)")
    p.add_argument("--flood-rate", type=at.positive, default=None, help="valid messages per second (full: 20000)")
    p.add_argument("--flood-seconds", type=at.positive, default=None, help="wall seconds of flood (full: 20)")
    p.add_argument("--calm-seconds", type=at.positive, default=None, help="the calm baseline's wall seconds")
    p.add_argument("--cycles", type=at.int_range(1, 1000), default=None,
                   help="kill / stop cycles per process and fault (full: 5)")
    p.add_argument("--write-cycles", type=at.int_range(1, 1000), default=None,
                   help="kill -9 cycles per kind of write (full: 10)")
    p.add_argument("--forged", type=at.int_range(3, 10_000_000), default=None,
                   help="unsigned, wrongly signed and replayed commands in all (full: 10^5)")
    p.add_argument("--seed", type=at.int_range(0, 2**32 - 1), default=1)
    p.add_argument("--out", default=None, metavar="FILE",
                   help="the markdown report (default RELIABILITY.md for a full soak, none for --quick)")
    p.add_argument("--json", default=None, metavar="FILE", help="every figure as JSON")


def _log(text: str) -> None:
    print(text, flush=True)


def run(args) -> int:
    from ..bench.cli import machine
    from ..preflight import writable_dir

    knobs = dict(QUICK if args.quick else FULL)
    for k in knobs:
        v = getattr(args, k)
        if v is not None:
            knobs[k] = v
    out = args.out or (None if args.quick else "RELIABILITY.md")
    for path in (out, args.json):
        if path:
            writable_dir("--out" if path == out else "--json", os.path.dirname(os.path.abspath(path)))
    parts = args.only or PARTS
    rng = random.Random(args.seed)
    res: dict = {}
    ok = True
    t0 = time.monotonic()
    _log(f"fcuemu soak{' --quick' if args.quick else ''}: {', '.join(parts)}; {knobs}")
    if "fuzz" in parts or "flood" in parts:
        from . import traffic

        only = ({"calm", "api", "gcs", "serial", "hil"} if "fuzz" in parts else set()) | \
            ({"flood"} if "flood" in parts else set())
        rows = traffic.run(args.seed, knobs["frames"], knobs["flood_rate"], knobs["flood_seconds"],
                           knobs["calm_seconds"], shared=args.quick, only=only, log=_log)
        res["traffic"] = rows
        ok &= all(r["alive"] and r["answered"] for r in rows)
    if "signing" in parts:
        from .forgery import forged_commands

        _log("signing: forged commands")
        res["signing"] = forged_commands(args.seed, knobs["forged"])
        ok &= res["signing"]["ok"]
        _log(f"  {res['signing']['forged_accepted']} of {res['signing']['forged']} forged commands accepted")
    if "faults" in parts:
        from . import faults

        _log("faults: kill -9 and SIGSTOP")
        pairs = (("fcu", "kill"), ("sim", "stop"), ("launcher", "kill")) if args.quick else faults.ALL_PAIRS
        res["faults"] = faults.run(rng.randrange(2**31), knobs["cycles"], pairs, log=_log)
        ok &= res["faults"]["ok"]
    if "writes" in parts:
        from . import writes

        _log("writes interrupted by kill -9")
        res["writes"] = {"parameters": writes.params_kill(rng, knobs["write_cycles"], _log),
                         "keys": writes.keys_kill(rng, knobs["write_cycles"], _log),
                         "missions": writes.missions_kill(rng, knobs["write_cycles"], _log)}
        ok &= all(r["ok"] for r in res["writes"].values())
    if "disk" in parts:
        from . import fulldisk

        _log("a full disk")
        res.setdefault("writes", {})["full disk"] = fulldisk.run(_log)
        ok &= res["writes"]["full disk"]["ok"]
        _log(f"  {res['writes']['full disk']['mode']}: "
             + ", ".join(f"{k} {'ok' if r['ok'] else 'PROBLEM'}" for k, r in res["writes"]["full disk"]["rows"].items()))
    res["wall_s"] = time.monotonic() - t0
    res["ok"] = bool(ok)
    res["knobs"] = knobs
    command = "fcuemu soak " + " ".join(sys.argv[2:]) if len(sys.argv) > 2 and sys.argv[1] == "soak" else \
        "fcuemu soak" + (" --quick" if args.quick else "")
    if args.json:
        from fcuemu.iolib.files import atomic_write

        atomic_write(args.json, json.dumps(res, indent=1, default=str))
    if out:
        from fcuemu.iolib.files import atomic_write

        from .report import markdown

        atomic_write(out, markdown(res, command, machine()))
        _log(f"wrote {out}")
    _log(f"soak {'passed' if ok else 'FAILED'} in {res['wall_s']:.0f} s")
    return 0 if ok else 1
