"""`fcuemu replay`: open-loop replay of rotor speeds through the plant (no firmware, no sensors).

    fcuemu replay --airframe luukkonen --inputs in.csv --out out.csv [--ground] [--physics-dt-us 4000]

Input CSV: header with columns t, w1, w2, w3, w4 (others ignored): time in s, rotor speed commands
in rad/s in PX4 motor order, each row held until the next one. Times may repeat but never go
back; they are rounded to whole microseconds. Lines starting with '#' are skipped.
Output CSV: t,x,y,z,vx,vy,vz,qw,qx,qy,qz,p,q,r,roll,pitch,yaw,w1,w2,w3,w4 at each input time:
the state reached at that time (before that row's command acts), NED/FRD, SI, angles in rad,
w the actual rotor speeds (the motor lag applies).
The vehicle starts at rest, level, heading north, at the origin, with its rotors already at the
first row's speeds (a hover log starts in equilibrium); airborne unless --ground.
Speeds above the airframe's omega_max are clamped (with a warning).
Bad input: one line on stderr and exit status 2.
"""

from __future__ import annotations

import csv
import math
import os
import sys

INPUT_COLUMNS = ("t", "w1", "w2", "w3", "w4")
OUTPUT_COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "p", "q", "r",
                  "roll", "pitch", "yaw", "w1", "w2", "w3", "w4")
EXIT_BAD_INPUT = 2


class ReplayError(Exception):
    """Bad input: the message is the one line the user sees."""


def add_arguments(parser) -> None:
    parser.add_argument("--airframe", required=True, help="stock airframe name or a path to a .toml file")
    parser.add_argument("--inputs", required=True, metavar="IN.csv", help="CSV with columns t,w1,w2,w3,w4 (s, rad/s)")
    parser.add_argument("--out", required=True, metavar="OUT.csv", help="where to write the state at each input time")
    parser.add_argument("--ground", action="store_true", help="start resting on the ground (default: airborne, no ground)")
    parser.add_argument("--physics-dt-us", type=int, default=4000, metavar="N",
                        help="physics step in microseconds (default 4000, as in the lockstep sim)")


def read_inputs(path: str) -> list[tuple[float, tuple[float, float, float, float]]]:
    """[(t_s, (w1, w2, w3, w4))] from the input CSV; raises ReplayError naming the line and column."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            lines = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise ReplayError(f"cannot read inputs file {path}: {getattr(e, 'strerror', None) or e}") from None
    numbered = [(i, row) for i, row in enumerate(lines, start=1)
                if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")]
    if not numbered:
        raise ReplayError(f"{path}: empty file (need a header with columns {','.join(INPUT_COLUMNS)})")
    header = [c.strip() for c in numbered[0][1]]
    missing = [c for c in INPUT_COLUMNS if c not in header]
    if missing:
        raise ReplayError(f"{path}: missing column(s) {', '.join(missing)} (header has: {','.join(header)}; "
                          f"need {','.join(INPUT_COLUMNS)})")
    idx = [header.index(c) for c in INPUT_COLUMNS]
    rows = []
    last_t = None
    for lineno, row in numbered[1:]:
        vals = []
        for name, i in zip(INPUT_COLUMNS, idx):
            if i >= len(row):
                raise ReplayError(f"{path} line {lineno}: missing value for column {name}")
            text = row[i].strip()
            try:
                v = float(text)
            except ValueError:
                raise ReplayError(f"{path} line {lineno}: column {name}: not a number: {text!r}") from None
            if not math.isfinite(v):
                raise ReplayError(f"{path} line {lineno}: column {name}: not a finite number: {text!r}")
            if name != "t" and v < 0:
                raise ReplayError(f"{path} line {lineno}: column {name}: negative rotor speed {v} rad/s")
            vals.append(v)
        t = vals[0]
        if last_t is not None and t < last_t:
            raise ReplayError(f"{path} line {lineno}: time goes backwards ({t} s after {last_t} s)")
        last_t = t
        rows.append((t, tuple(vals[1:])))
    if not rows:
        raise ReplayError(f"{path}: no data rows after the header")
    return rows


def replay(airframe, rows, ground: bool = False, physics_dt_us: int = 4000) -> list[tuple]:
    """Output rows (OUTPUT_COLUMNS) for input rows [(t_s, w)]; pure apart from the plant it builds."""
    from fcuemu.sim.dynamics import euler_from_quat, rest_state
    from fcuemu.sim.motors import clamp_speed_commands
    from fcuemu.sim.plant import Plant, PlantConfig

    plant = Plant(airframe, PlantConfig(noise=False, ground=ground, physics_dt_us=physics_dt_us))
    w0 = clamp_speed_commands(rows[0][1], airframe.omega_max_rad_s)
    plant.set_state(rest_state((0.0, 0.0, 0.0), 0.0, w0))
    out = []
    t0_us = int(round(rows[0][0] * 1e6))
    for i, (t, w) in enumerate(rows):
        if i:
            plant.advance(int(round(t * 1e6)) - t0_us - plant.time_us)
        x = plant.x
        out.append((t, *x[0:13], *euler_from_quat(*x[6:10]), *x[13:17]))
        plant.set_rotor_speed_command(w)
    return out


def write_outputs(path: str, out_rows) -> None:
    import io

    from fcuemu.iolib.files import atomic_write

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(OUTPUT_COLUMNS)
    for row in out_rows:
        w.writerow([repr(float(v)) for v in row])
    if not os.path.isdir(os.path.dirname(os.path.abspath(path))):
        raise ReplayError(f"cannot write {path}: no directory {os.path.dirname(os.path.abspath(path))}")
    try:
        atomic_write(path, buf.getvalue())  # a full disk or a kill leaves no half-written file
    except OSError as e:
        raise ReplayError(f"cannot write {path}: {e.strerror or e}") from None


def run(args) -> int:
    try:
        from fcuemu.sim.airframe import AirframeError, load_airframe

        if args.physics_dt_us <= 0:
            raise ReplayError(f"--physics-dt-us must be a positive number of microseconds (got {args.physics_dt_us})")
        try:
            airframe = load_airframe(args.airframe)
        except AirframeError as e:
            raise ReplayError(str(e)) from None
        rows = read_inputs(args.inputs)
        w_max = airframe.omega_max_rad_s
        over = [(t, w) for t, w in rows if max(w) > w_max]
        if over:
            print(f"fcuemu replay: warning: {len(over)} row(s) ask for more than {airframe.name}'s omega_max "
                  f"{w_max:g} rad/s (first at t = {over[0][0]} s); clamped", file=sys.stderr)
        write_outputs(args.out, replay(airframe, rows, args.ground, args.physics_dt_us))
    except ReplayError as e:
        print(f"fcuemu replay: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return 0
