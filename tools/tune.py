"""`fcuemu tune`: automatic gain tuning on simulated step responses (scipy.optimize on lockstep MIL runs).

    fcuemu tune --axis roll|pitch|yaw|z|x|y [--controller pid|pd|euler-pid|euler-pd|backstepping]
                [--objective itae|ise] [--max-overshoot P] [--min-phase-margin DEG] [--budget N]
                [--airframe NAME] [--start FILE] [--params OUT.json] [--report DIR]

What it does:
* the step experiment of `fcuemu analyze step` (tools.analyze.experiments): the firmware's core and the
  plant in lockstep, the hover flown once and branched (deepcopy) for each candidate, whose gains are
  set at the OFFBOARD hold, before the settle time and the step;
* the objective: ITAE (default) or ISE of the step error (in units of the step) on the true state;
* constraints: the peak overshoot (%, MIL) and the phase margin (deg, the loop broken at the plant input
  in the hover linearisation of the firmware's code, `tools.analyze.linear`; roll, pitch, yaw and z)
  as penalties; every gain stays inside its parameter's range (what the fcu accepts);
* the search: bounded Nelder-Mead (scipy.optimize.minimize) in log-gain space from the current gains,
  at most --budget simulated steps; the best candidate that meets the constraints wins (the start
  counts, so the result is never worse than it);
* the output: a parameter file the fcu loads (`fcuemu sitl --params FILE`), JSON
  {"format": "fcuemu-params-1", "params": {...}} with the tuned gains (and ATT_CTRL_MODE / zeroed I's
  for a non-default controller), plus report.md / report.json / PNG with before and after.

Note: the fcu *binds* its --params file (PX4-style persistence): parameters set during a flight are
saved back into it. Keep a copy if the file must stay as tuned.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time

import numpy as np

# (ATT_CTRL_MODE, axis) -> tuned parameters; the position axes are the same for every attitude law
TUNABLE = {
    (0, "roll"): ("MC_ROLL_P", "MC_ROLLRATE_P", "MC_ROLLRATE_I", "MC_ROLLRATE_D"),
    (0, "pitch"): ("MC_PITCH_P", "MC_PITCHRATE_P", "MC_PITCHRATE_I", "MC_PITCHRATE_D"),
    (0, "yaw"): ("MC_YAW_P", "MC_YAWRATE_P", "MC_YAWRATE_I"),
    (1, "roll"): ("EUL_ROLL_P", "EUL_ROLL_I", "EUL_ROLL_D"),
    (1, "pitch"): ("EUL_PITCH_P", "EUL_PITCH_I", "EUL_PITCH_D"),
    (1, "yaw"): ("EUL_YAW_P", "EUL_YAW_I", "EUL_YAW_D"),
    (2, "roll"): ("BS_C1", "BS_C2"),
    (2, "pitch"): ("BS_C3", "BS_C4"),
    (2, "yaw"): ("BS_C5", "BS_C6"),
    (3, "roll"): ("ANG_KP", "ANG_KI", "ANG_KD"),   # one set for the three axes (controller.m)
    (3, "pitch"): ("ANG_KP", "ANG_KI", "ANG_KD"),
    (3, "yaw"): ("ANG_KP", "ANG_KI", "ANG_KD"),
    "z": ("MPC_Z_P", "MPC_Z_VEL_P_ACC", "MPC_Z_VEL_I_ACC"),
    "x": ("MPC_XY_P", "MPC_XY_VEL_P_ACC", "MPC_XY_VEL_I_ACC", "MPC_XY_VEL_D_ACC"),
    "y": ("MPC_XY_P", "MPC_XY_VEL_P_ACC", "MPC_XY_VEL_I_ACC", "MPC_XY_VEL_D_ACC"),
}
PM_AXES = ("roll", "pitch", "yaw", "z")


def tunable(axis: str, controller: str) -> tuple:
    from .analyze.experiments import CONTROLLERS, INTEGRAL_PARAMS

    mode, pd = CONTROLLERS[controller]
    names = TUNABLE[axis] if axis in ("x", "y", "z") else TUNABLE[(mode, axis)]
    if pd:
        names = tuple(n for n in names if n not in INTEGRAL_PARAMS)
    return names


def add_arguments(p) -> None:
    from fcuemu.iolib import argtypes as at
    from fcuemu.sim.airframe import MOTOR_MODELS

    from .airframes import airframe_arg

    p.add_argument("--axis", required=True, choices=("roll", "pitch", "yaw", "z", "x", "y"))
    p.add_argument("--controller", default="pid", help="pid, pd, euler-pid, euler-pd, backstepping, seed001-pid or seed001-pd")
    p.add_argument("--objective", choices=("itae", "ise"), default="itae")
    p.add_argument("--max-overshoot", type=at.non_negative, default=None, metavar="P", help="peak overshoot limit, %%")
    p.add_argument("--min-phase-margin", type=at.number(0, 180), default=None, metavar="DEG",
                   help="phase margin floor, deg (roll, pitch, yaw, z)")
    p.add_argument("--budget", type=at.int_range(2, 100_000), default=60,
                   help="simulated steps the search may fly (default 60)")
    p.add_argument("--airframe", default="luukkonen", type=airframe_arg)
    p.add_argument("--motor-model", choices=MOTOR_MODELS, default=None)
    p.add_argument("--size", type=at.number(), default=None,
                   help="step size (deg for angles, m for x/y/z); default as analyze step")
    p.add_argument("--settle", type=at.positive, default=None, help="s from the hold (new gains) to the step")
    p.add_argument("--record", type=at.positive, default=None, help="s after the step")
    p.add_argument("--wind", type=at.ned, default="0,0,0", help="constant wind N,E,D m/s during the step")
    p.add_argument("--torque", type=at.vector(("X", "Y", "Z")), default="0,0,0",
                   help="constant external torque X,Y,Z N m during the step")
    p.add_argument("--noise", action="store_true")
    p.add_argument("--seed", type=at.int_range(0, 2**63 - 1), default=0)
    p.add_argument("--start", default=None, metavar="FILE", type=at.existing_file("parameter file"),
                   help="start from this parameter file's values")
    p.add_argument("--params", default=None, metavar="OUT", help="where to write the tuned parameter file "
                                                                 "(default REPORT/tuned_params.json)")
    p.add_argument("--report", default=None, metavar="DIR")


class Tuner:
    """The objective and constraints of one tuning problem; `evaluate(values)` flies one candidate."""

    def __init__(self, cfg, names: tuple, objective: str = "itae", max_overshoot: float | None = None,
                 min_phase_margin: float | None = None, base_params: dict | None = None):
        from fcuemu.fcu.params.registry import all_definitions

        from .analyze.experiments import StepExperiment

        self.cfg = cfg
        self.names = names
        self.objective = objective
        self.max_overshoot = max_overshoot
        self.min_pm = min_phase_margin
        if min_phase_margin is not None and cfg.axis not in PM_AXES:
            raise ValueError(f"--min-phase-margin needs the linear model: axes {', '.join(PM_AXES)}")
        self.base = dict(base_params or {})
        defs = all_definitions()
        self.defs = {n: defs[n] for n in names}
        self.exp = StepExperiment(cfg)
        self.hover = self.exp.hover()  # baseline gains (and the controller's) up to the hold
        reg = self.hover.params
        self.start = {n: float(reg[n]) for n in names}
        self.history: list[dict] = []
        self._af = None

    # -- search space: log of each gain, bounded by its parameter range ---------------------------
    def bounds(self) -> list:
        out = []
        for n in self.names:
            d = self.defs[n]
            v = max(self.start[n], 1e-6)
            lo = d.min if d.min > 0 else min(v / 20.0, d.max / 1000.0)
            out.append((math.log(lo), math.log(d.max)))
        return out

    def to_values(self, z) -> dict:
        from fcuemu.fcu.params.registry import to_float32

        out = {}
        for n, zi, (lo, hi) in zip(self.names, z, self.bounds()):
            v = to_float32(math.exp(min(max(zi, lo), hi)))
            d = self.defs[n]
            v = min(max(v, d.min), d.max)
            out[n] = v
        return out

    def x0(self) -> np.ndarray:
        return np.array([math.log(max(self.start[n], math.exp(b[0]))) for n, b in zip(self.names, self.bounds())])

    # -- one candidate ------------------------------------------------------------------------------
    def phase_margin(self, values: dict) -> float:
        from .analyze.experiments import resolve_airframe
        from .analyze.linear import analyse_axis

        if self._af is None:
            self._af = resolve_airframe(self.cfg.airframe, self.cfg.motor_model)
        p = dict(self.base)
        p.update(values)
        return float(analyse_axis(self._af, self.cfg.axis, self.cfg.controller, p)["pm_deg"])

    def evaluate(self, values: dict) -> dict:
        from .analyze.experiments import branch

        t0 = time.perf_counter()
        res = self.exp.finish(branch(self.hover), dict(values))
        m = res.metrics
        pm = self.phase_margin(values) if self.cfg.axis in PM_AXES else math.nan
        j = m[self.objective]
        viol = 0.0
        if self.max_overshoot is not None:
            viol += max(0.0, m["overshoot_pct"] - self.max_overshoot) / max(1.0, self.max_overshoot)
        if self.min_pm is not None:
            viol += max(0.0, self.min_pm - pm) / max(1.0, self.min_pm) if math.isfinite(pm) else 1.0
        ok = res.ok and all(math.isfinite(m[k]) for k in (self.objective, "overshoot_pct"))
        rec = {"values": dict(values), "objective": j, "overshoot_pct": m["overshoot_pct"], "phase_margin_deg": pm,
               "violation": viol, "feasible": ok and viol == 0.0, "ok": ok, "metrics": m, "result": res,
               "wall_s": time.perf_counter() - t0}
        self.history.append(rec)
        return rec

    def cost(self, rec: dict, j0: float) -> float:
        if not rec["ok"] or not math.isfinite(rec["objective"]):
            return 1e3 * j0
        return rec["objective"] + 10.0 * j0 * rec["violation"]

    def run(self, budget: int) -> tuple[dict, dict]:
        """(start record, best feasible record) after at most `budget` evaluations."""
        from scipy.optimize import minimize

        start = self.evaluate(self.start)
        j0 = max(start["objective"], 1e-9)
        cache = {}

        def f(z):
            vals = self.to_values(z)
            key = tuple(vals[n] for n in self.names)
            if key not in cache:
                if len(self.history) >= budget:
                    return 1e6 * j0
                cache[key] = self.cost(self.evaluate(vals), j0)
            return cache[key]

        x0 = self.x0()
        n = len(x0)
        simplex = [x0] + [x0 + np.where(np.arange(n) == i, 0.35, 0.0) for i in range(n)]
        minimize(f, x0, method="Nelder-Mead", bounds=self.bounds(),
                 options={"maxfev": max(1, budget - 1), "initial_simplex": np.array(simplex), "xatol": 0.01,
                          "fatol": 1e-4 * j0})
        feasible = [r for r in self.history if r["feasible"]]
        best = min(feasible, key=lambda r: r["objective"]) if feasible else None
        return start, best


def param_file(values: dict, controller: str) -> dict:
    from .analyze.experiments import controller_params

    out = {k: v for k, v in controller_params(controller).items() if k != "ATT_CTRL_MODE" or v != 0}
    from fcuemu.fcu.params.registry import all_definitions

    defs = all_definitions()
    out = {k: v for k, v in out.items() if defs[k].min <= v <= defs[k].max}  # the fcu refuses the rest
    out.update(values)
    return {"format": "fcuemu-params-1", "params": dict(sorted(out.items()))}


def run(args) -> int:
    from .analyze.cli import load_params_file
    from .analyze.experiments import CONTROLLERS, StepConfig
    from .analyze.report import Report, pyplot

    if args.controller not in CONTROLLERS:
        from fcuemu.iolib.argtypes import suggest

        print(f"fcuemu tune: --controller: unknown controller {args.controller!r}{suggest(args.controller, CONTROLLERS)} "
              f"(one of {', '.join(CONTROLLERS)})", file=sys.stderr)
        return 2
    angle = args.axis in ("roll", "pitch", "yaw")
    size = None if args.size is None else (math.radians(args.size) if angle else args.size)
    base = load_params_file(args.start) if args.start else {}
    cfg = StepConfig(args.axis, args.controller, size, args.airframe, args.motor_model, args.noise, args.seed,
                     args.wind, args.torque, settle_s=args.settle,
                     record_s=args.record, params=base)
    names = tunable(args.axis, args.controller)
    report_dir = args.report or os.path.join(os.getcwd(), "fcuemu-report", f"tune-{args.axis}-{args.controller}")
    out_path = args.params or os.path.join(report_dir, "tuned_params.json")
    from .preflight import writable_dir

    writable_dir("--report", report_dir)  # before the search, not after it
    writable_dir("--params", os.path.dirname(os.path.abspath(out_path)))
    try:
        tuner = Tuner(cfg, names, args.objective, args.max_overshoot, args.min_phase_margin, base)
    except (ValueError, RuntimeError) as e:
        print(f"fcuemu tune: {e}", file=sys.stderr)
        return 2
    wall0 = time.perf_counter()
    start, best = tuner.run(max(2, args.budget))
    wall = time.perf_counter() - wall0
    rep = Report(report_dir, f"fcuemu tune: {args.axis} ({args.controller}) on {args.airframe}")
    cons = []
    if args.max_overshoot is not None:
        cons.append(f"overshoot <= {args.max_overshoot:g} %")
    if args.min_phase_margin is not None:
        cons.append(f"phase margin >= {args.min_phase_margin:g} deg")
    rep.text(f"Objective {args.objective.upper()} of a {math.degrees(cfg.size) if angle else cfg.size:g} "
             f"{'deg' if angle else 'm'} step (lockstep MIL); constraints: {', '.join(cons) or 'none'}; "
             f"{len(tuner.history)} simulated steps in {wall:.1f} s; Nelder-Mead in log-gain space within the "
             "parameters' ranges.")
    k = math.degrees if angle else (lambda v: v)
    after = best or start
    rows = []
    for label, r in (("before", start), ("after", after)):
        m = r["metrics"]
        rows.append([label, r["objective"], m["rise_time_s"], m["overshoot_pct"], m["settling_time_s"],
                     k(m["steady_state_error"]), r["phase_margin_deg"], m["effort_rms"], r["feasible"]])
    rep.table("Before / after", ["", args.objective.upper(), "rise s", "overshoot %", "settling s", "e_ss",
                                 "PM deg", "effort rms", "meets constraints"], rows)
    rep.table("Gains", ["parameter", "before", "after", "range"],
              [[n, start["values"][n], after["values"][n], f"[{tuner.defs[n].min:g}, {tuner.defs[n].max:g}]"]
               for n in names])
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 7))
    for label, r in (("before", start), ("after", after)):
        res = r["result"]
        a1.plot(res.t, [k(v) for v in res.y], label=label)
    a1.plot(start["result"].t, [k(v) for v in start["result"].ref], "k--", lw=1, label="setpoint")
    a1.set_xlabel("time from the step (s)")
    a1.set_ylabel(f"{args.axis} ({'deg' if angle else 'm'})")
    a1.legend(fontsize=8)
    a1.grid(True, alpha=0.3)
    a2.semilogy([r["objective"] for r in tuner.history], ".-", label=args.objective.upper())
    a2.semilogy([i for i, r in enumerate(tuner.history) if r["feasible"]],
                [r["objective"] for r in tuner.history if r["feasible"]], "go", mfc="none", label="feasible")
    a2.set_xlabel("evaluation")
    a2.legend(fontsize=8)
    a2.grid(True, which="both", alpha=0.3)
    rep.figure(fig, "tune.png", "before / after and the search")
    rep.data = {"axis": args.axis, "controller": args.controller, "airframe": args.airframe,
                "objective": args.objective, "max_overshoot_pct": args.max_overshoot,
                "min_phase_margin_deg": args.min_phase_margin, "evaluations": len(tuner.history),
                "before": {k_: v for k_, v in start.items() if k_ != "result"},
                "after": {k_: v for k_, v in after.items() if k_ != "result"},
                "history": [{k_: v for k_, v in r.items() if k_ not in ("result", "metrics")} for r in tuner.history]}
    if best is None:
        rep.text("No candidate (not even the start) meets the constraints: no parameter file written.")
        rep.write()
        return 1
    payload = param_file({**{n: v for n, v in base.items() if n not in names}, **best["values"]}, args.controller)
    from fcuemu.iolib.files import atomic_write

    atomic_write(out_path, json.dumps(payload, indent=1, sort_keys=True))
    rep.text(f"Parameter file: {out_path} (load with `fcuemu sitl --params {out_path}`).")
    rep.data["params_file"] = out_path
    rep.data["params"] = payload["params"]
    rep.write()
    return 0
