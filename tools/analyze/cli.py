"""`fcuemu analyze`: the seeds' response studies on the firmware's own control code.

    fcuemu analyze step --axis roll|pitch|yaw|z|x|y [--controller pid,pd,euler-pid,euler-pd,backstepping]
                        [--airframe NAME] [--size S] [--wind N,E,D] [--torque X,Y,Z] [--noise] ...
    fcuemu analyze linear [--axis roll,pitch,yaw,z] [--controller ...] [--airframe NAME] [--mil-check]
    fcuemu analyze open-loop [--airframe seed001] [--delta PCT] [--duration S]
    fcuemu analyze motor [--airframe seed001]

Every command writes report.md, report.json and PNG plots to --report DIR (default
./fcuemu-report/analyze-<command>[-<axis>]) and prints its tables.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys

import numpy as np

from fcuemu.iolib import argtypes as at
from fcuemu.iolib.args import parse_assignments
from fcuemu.sim.airframe import MOTOR_MODELS

from ..airframes import airframe_arg
from .experiments import (AXES, AXIS_DEFAULTS, CONTROLLERS, INTEGRAL_PARAMS, StepConfig, check_pd_params,
                          resolve_airframe, run_step)
from .report import Report, fmt_complex, pyplot

DEFAULT_CONTROLLERS = "pid,pd,euler-pid,euler-pd,backstepping"


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="analysis", metavar="ANALYSIS")
    s = sub.add_parser("step", help="closed-loop step responses in lockstep MIL, controllers side by side")
    s.add_argument("--axis", default="roll", help=f"one or more of {','.join(AXES)} (comma-separated)")
    _common(s)
    s.add_argument("--size", type=at.number(), default=None,
                   help="step size: deg for roll/pitch/yaw, m for x/y/z (z up); default " +
                        ", ".join(f"{a} {math.degrees(v[0]) if a in ('roll', 'pitch', 'yaw') else v[0]:g}"
                                  for a, v in AXIS_DEFAULTS.items()))
    s.add_argument("--wind", default="0,0,0", help="constant wind N,E,D m/s from the hold on (a force through drag)")
    s.add_argument("--torque", default="0,0,0", help="constant external body torque X,Y,Z N m (FRD) from the hold on")
    s.add_argument("--noise", action="store_true", help="sensor noise on (default off)")
    s.add_argument("--seed", type=at.int_range(0, 2**63 - 1), default=0)
    s.add_argument("--alt", type=at.number(0.5, 1000), default=5.0, help="hover height for the step (m)")
    s.add_argument("--settle", type=at.positive, default=None,
                   help="s from the OFFBOARD hold (and the disturbance) to the step")
    s.add_argument("--record", type=at.positive, default=None, help="s recorded after the step")
    s.add_argument("--no-linear", action="store_true", help="do not overlay the linear prediction (roll/pitch/yaw/z)")
    s = sub.add_parser("linear", help="hover linearisation: transfer functions, poles/zeros, Bode, margins, bandwidth")
    s.add_argument("--axis", default="roll,pitch,yaw,z", help="roll, pitch, yaw, z (comma-separated)")
    _common(s)
    s.add_argument("--mil-check", action="store_true", help="compare the linear step with a small MIL step per loop")
    s = sub.add_parser("open-loop", help="seed 001's open-loop study: rotor / voltage steps through the replay path")
    s.add_argument("--airframe", default="seed001", type=airframe_arg)
    s.add_argument("--motor-model", choices=MOTOR_MODELS, default=None, help="override the airframe's motor model")
    s.add_argument("--delta", type=at.number(0, 100, lo_open=True), default=1.0,
                   help="step size, %% of the hover rotor speed")
    s.add_argument("--duration", type=at.number(0, 600, lo_open=True), default=1.5, help="s after the step")
    s.add_argument("--report", default=None, metavar="DIR")
    s = sub.add_parser("motor", help="the DC motor model's step responses (ODE, plant, first-order lag)")
    s.add_argument("--airframe", default="seed001", type=airframe_arg, help="an airframe with [motors.dc] constants")
    s.add_argument("--report", default=None, metavar="DIR")


def _common(s) -> None:
    s.add_argument("--controller", default=DEFAULT_CONTROLLERS,
                   help=f"one or more of {','.join(CONTROLLERS)} (comma-separated; pd = the law with "
                        f"{', '.join(INTEGRAL_PARAMS)} zeroed)")
    s.add_argument("--airframe", default="luukkonen", type=airframe_arg)
    s.add_argument("--motor-model", choices=MOTOR_MODELS, default=None, help="override the airframe's motor model")
    s.add_argument("--params", default=None, metavar="FILE", type=at.existing_file("parameter file"),
                   help="a parameter file (fcuemu-params-1 JSON) on top")
    s.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a parameter on top")
    s.add_argument("--report", default=None, metavar="DIR")


def _vec3(text: str, what: str) -> tuple:
    try:
        return at.vector(("X", "Y", "Z"))(text)
    except at.ArgumentTypeError as e:
        raise at.InputError(f"{what}: {e}") from None


def load_params_file(path: str) -> dict:
    """A parameter file's values, every entry checked against the firmware's definitions (ParamError)."""
    from fcuemu.fcu.params.registry import all_definitions, read_param_file

    return read_param_file(path, all_definitions())


def extra_params(args) -> dict:
    from fcuemu.iolib.schema import SchemaError

    from ..scenario.schema import check_params

    out = load_params_file(args.params) if getattr(args, "params", None) else {}
    try:
        sets = parse_assignments(getattr(args, "set", []), "--set")
        out.update(check_params(sets, "--set"))
    except (ValueError, SchemaError) as e:
        raise at.InputError(str(e).replace("--set.", "--set ", 1)) from None
    return out


def _list(text: str, allowed, what: str) -> list:
    try:
        return at.one_of_list(allowed, what)(text)
    except at.ArgumentTypeError as e:
        raise at.InputError(f"--{what}: {e}") from None


def run(args) -> int:
    kind = getattr(args, "analysis", None)
    if kind is None:
        print("fcuemu analyze: choose one of step, linear, open-loop, motor (see --help)", file=sys.stderr)
        return 2
    try:
        return {"step": run_step_cmd, "linear": run_linear_cmd, "open-loop": run_openloop_cmd,
                "motor": run_motor_cmd}[kind](args)
    except (ValueError, RuntimeError) as e:
        print(f"fcuemu analyze {kind}: {e}", file=sys.stderr)
        return 2


def _report_dir(args, name: str) -> str:
    return args.report or os.path.join(os.getcwd(), "fcuemu-report", name)


# ======================================================================================== step
STEP_COLUMNS = ("controller", "rise s", "overshoot %", "settling s", "e_ss", "e_ss %", "pre-step err", "ITAE", "ISE",
                "effort rms", "du peak", "sat %", "ok")


def step_rows(results, angle: bool) -> list:
    k = math.degrees if angle else (lambda v: v)
    rows = []
    for r in results:
        m = r.metrics
        rows.append([r.config.controller, m["rise_time_s"], m["overshoot_pct"], m["settling_time_s"],
                     k(m["steady_state_error"]), m["steady_state_error_pct"], k(m["pre_step_error"]), m["itae"],
                     m["ise"], m["effort_rms"], m["du_peak"], m["sat_pct"], r.ok])
    return rows


def run_step_cmd(args) -> int:
    axes = _list(args.axis, AXES, "axis")
    ctrls = _list(args.controller, tuple(CONTROLLERS), "controller")
    wind, torque = _vec3(args.wind, "--wind"), _vec3(args.torque, "--torque")
    extra = extra_params(args)
    for c in ctrls:
        check_pd_params(c, extra)
    name = "analyze-step-" + "-".join(axes)
    rep = Report(_report_dir(args, name), f"fcuemu analyze step: {', '.join(axes)} on {args.airframe}")
    dist = []
    if any(wind):
        dist.append(f"wind {wind} m/s NED")
    if any(torque):
        dist.append(f"external torque {torque} N m FRD")
    rep.text(f"Lockstep MIL (firmware core + plant in-process), noise {'on' if args.noise else 'off'}, seed {args.seed}; "
             f"disturbance: {', '.join(dist) or 'none'} (from the OFFBOARD hold on). Metrics on the true state; "
             "angles in deg, positions in m (z up). pd variants: " + ", ".join(INTEGRAL_PARAMS) + " = 0.")
    plt = pyplot()
    rep.data = {"airframe": args.airframe, "noise": args.noise, "wind_ned_m_s": wind, "torque_frd_nm": torque,
                "params": extra, "axes": {}}
    for axis in axes:
        angle = axis in ("roll", "pitch", "yaw")
        size = None if args.size is None else (math.radians(args.size) if angle else args.size)
        results = []
        for c in ctrls:
            cfg = StepConfig(axis, c, size, args.airframe, args.motor_model, args.noise, args.seed, wind, torque,
                             args.alt, args.settle, args.record, dict(extra))
            results.append(run_step(cfg))
        cfg0 = results[0].config
        unit = "deg" if angle else "m"
        rep.table(f"{axis} step of {math.degrees(cfg0.size) if angle else cfg0.size:g} {unit} "
                  f"(e_ss, pre-step error in {unit})", list(STEP_COLUMNS), step_rows(results, angle))
        relaxed = sorted({n for r in results for n in r.relaxed})
        if relaxed:
            rep.text(f"Outside PX4's range in this analysis only: {', '.join(relaxed)}.")
        for r in results:
            if not r.ok:
                rep.text(f"{r.config.controller}: not ok: {r.note}.")
        lin = {}
        if not args.no_linear and axis in ("roll", "pitch", "yaw", "z"):
            from .linear import build_loop

            af = resolve_airframe(args.airframe, args.motor_model)
            for c in ctrls:
                try:
                    loop = build_loop(af, axis, c, extra)
                    t_l, y_l = loop.step(cfg0.record_s, cfg0.size)
                    lin[c] = (t_l, y_l)
                except Exception as e:  # the overlay is a bonus; say why it is missing
                    rep.text(f"(no linear prediction for {c}: {e})")
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
        k = math.degrees if angle else (lambda v: v)
        for r in results:
            line, = a1.plot(r.t, [k(v) for v in r.y], label=r.config.controller)
            if r.config.controller in lin:
                t_l, y_l = lin[r.config.controller]
                y00 = r.metrics["y0"] if not any(wind) and not any(torque) else r.metrics["reference"] - r.config.size
                a1.plot(t_l, [k(y00 + v) for v in y_l], ":", color=line.get_color(), lw=1)
            a2.plot(r.t, r.u.mean(axis=1), color=line.get_color())
        a1.plot(results[0].t, [k(v) for v in results[0].ref], "k--", lw=1, label="setpoint")
        a1.set_ylabel(f"{axis} ({unit})")
        a1.set_title(f"{axis} step, {args.airframe}" + (" (dotted: linear prediction)" if lin else ""))
        a1.legend(fontsize=8)
        a1.grid(True, alpha=0.3)
        a2.set_ylabel("mean motor command u")
        a2.set_xlabel("time from the step (s)")
        a2.grid(True, alpha=0.3)
        rep.figure(fig, f"step_{axis}.png", f"{axis} step")
        rep.data["axes"][axis] = {r.config.controller: r.summary() for r in results}
    rep.write()
    return 0


# ====================================================================================== linear
def _dominant(poles_s) -> str:
    ps = [complex(p) for p in poles_s]
    if not ps:
        return "-"
    p = max(ps, key=lambda v: v.real)
    wn = abs(p)
    zeta = -p.real / wn if wn > 0 else 1.0
    # (margins of a loop that closes unstable say nothing: the pole does)
    return f"{fmt_complex(p)} (wn {wn:.3g}, zeta {zeta:.2f})" + (" UNSTABLE" if p.real > 1e-6 else "")


def run_linear_cmd(args) -> int:
    axes = _list(args.axis, ("roll", "pitch", "yaw", "z"), "axis")  # the options first: scipy takes seconds
    ctrls = _list(args.controller, tuple(CONTROLLERS), "controller")
    extra = extra_params(args)
    for c in ctrls:
        check_pd_params(c, extra)

    from .linear import analyse_axis
    from .linear_plant import analytic_plant, firmware_params, linearise_plant

    af = resolve_airframe(args.airframe, args.motor_model)
    rep = Report(_report_dir(args, "analyze-linear"), f"fcuemu analyze linear: {af.name} at hover")
    lp = linearise_plant(af, firmware_params(af, "pid", extra))
    rep.text(f"Hover: collective {lp.hover.thrust0:.4f} (normalised), rotor commands "
             f"{', '.join(f'{w:.2f}' for w in lp.hover.w_cmd0)} rad/s; motor model {af.motor_model}. "
             "Plant inputs are the controllers' normalised torque / thrust (through the firmware's mixer); "
             "roll/pitch/yaw close at 250 Hz, z at 50 Hz; margins at the plant input.")
    plt = pyplot()
    rep.data = {"airframe": af.name, "motor_model": af.motor_model, "hover": dataclasses.asdict(lp.hover),
                "A": lp.A, "B": lp.B, "states": lp.names, "inputs": ("roll_torque", "pitch_torque", "yaw_torque",
                                                                     "thrust"), "axes": {}}
    prow = []
    results = {}
    for axis in axes:
        results[axis] = [analyse_axis(af, axis, c, extra, lp) for c in ctrls]
        r0 = results[axis][0]
        za, pa, ka = analytic_plant(af, axis, lp) if af.motor_model == "lag" else (None, None, None)
        prow.append([axis, "; ".join(fmt_complex(p) for p in sorted(r0["plant_poles"], key=lambda v: -v.real)),
                     "; ".join(fmt_complex(z) for z in r0["plant_zeros"]) or "none", r0["plant_gain"],
                     "-" if pa is None else "; ".join(fmt_complex(p) for p in pa), "-" if ka is None else ka])
    rep.table("Open-loop plant per axis (normalised input -> rad, or m up for z)",
              ["axis", "poles (rad/s)", "zeros", "gain k", "analytic poles", "analytic k"], prow)
    rep.text("Analytic hover model: roll/pitch/yaw k / (s^2 (s + 1/tau)) with k = torque_per_unit / (I tau) "
             "(seed 001's Gr, Gp: 1 / (I s^2), with the motor lag); z: k / (s (s + A/m) (s + 1/tau)), "
             "k = thrust_per_unit / (m tau) (Gz with the linear drag).")
    for axis in axes:
        rows = []
        for r in results[axis]:
            rows.append([r["controller"], r["pm_deg"], r["w_gc_rad_s"], r["gm_db"], r["w_pc_rad_s"], r["gm_low_db"],
                         r["bandwidth_rad_s"], _dominant(r["cl_poles_s"]), ", ".join(r["controller_states"]) or "none"])
        rep.table(f"{axis}: loop margins (broken at the plant input) and closed-loop bandwidth",
                  ["controller", "PM deg", "w_gc rad/s", "GM dB", "w_pc rad/s", "GM low dB", "BW rad/s",
                   "dominant closed-loop pole (s-equivalent)", "controller states"], rows)
        if args.mil_check:
            _mil_check(rep, af, axis, results[axis], args, extra)
        fig, axs = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
        w = results[axis][0]["w"]
        g = results[axis][0]["loop"].plant_freq(w)
        axs[0].semilogx(w, 20 * np.log10(np.abs(g)), "k", lw=2, label="plant (open loop)")
        axs[1].semilogx(w, _phase(g), "k", lw=2)
        for r in results[axis]:
            line, = axs[0].semilogx(w, 20 * np.log10(np.abs(r["L"])), label=f"L {r['controller']}")
            axs[0].semilogx(w, 20 * np.log10(np.abs(r["T"])), "--", color=line.get_color(), lw=1)
            axs[1].semilogx(w, _phase(r["L"]), color=line.get_color())
        axs[0].axhline(0, color="grey", lw=0.5)
        axs[1].axhline(-180, color="grey", lw=0.5)
        axs[0].set_ylabel("magnitude (dB)")
        axs[0].set_ylim(-80, 80)
        axs[1].set_ylabel("phase (deg)")
        axs[1].set_xlabel("frequency (rad/s)")
        axs[0].set_title(f"{axis}: plant, loop gain L (solid) and closed loop T (dashed)")
        axs[0].legend(fontsize=8)
        for a in axs:
            a.grid(True, which="both", alpha=0.3)
        rep.figure(fig, f"bode_{axis}.png", f"Bode {axis}")
        fig, a = plt.subplots(figsize=(6, 6))
        th = np.linspace(0, 2 * np.pi, 200)
        a.plot(np.cos(th), np.sin(th), "k", lw=0.5)
        for r in results[axis]:
            p = r["cl_poles_z"]
            a.plot(np.real(p), np.imag(p), "x", label=r["controller"])
            z = r["cl_zeros_z"]
            a.plot(np.real(z), np.imag(z), "o", mfc="none", color=a.lines[-1].get_color())
        a.set_title(f"{axis}: closed-loop poles (x) and zeros (o), z-plane")
        a.set_aspect("equal")
        a.set_xlim(-1.5, 1.5)
        a.set_ylim(-1.5, 1.5)
        a.legend(fontsize=8)
        a.grid(True, alpha=0.3)
        rep.figure(fig, f"pzmap_{axis}.png", f"poles and zeros {axis}")
        rep.data["axes"][axis] = {r["controller"]: {k: v for k, v in r.items() if k not in ("loop", "w", "L", "T")}
                                  for r in results[axis]}
    rep.write()
    return 0


def _phase(h) -> np.ndarray:
    """Unwrapped phase in deg, starting in (-360, 0] at the lowest frequency."""
    ph = np.degrees(np.unwrap(np.angle(h)))
    return ph - 360.0 * math.ceil(ph[0] / 360.0 - 1e-9)


def _mil_check(rep, af, axis, results, args, extra) -> None:
    from .metrics import step_metrics

    rows = []
    size = AXIS_DEFAULTS[axis][0] * (0.2 if axis in ("roll", "pitch", "yaw") else 0.25)
    for r in results:
        t, y = r["loop"].step(AXIS_DEFAULTS[axis][2], size)
        ml = step_metrics(np.concatenate([[-0.1], t]), np.concatenate([[0.0], y]), 0.0, size, 0.0)
        mm = run_step(StepConfig(axis, r["controller"], size, args.airframe, args.motor_model, params=dict(extra))).metrics
        rows.append([r["controller"], ml["rise_time_s"], mm["rise_time_s"], ml["overshoot_pct"], mm["overshoot_pct"],
                     ml["settling_time_s"], mm["settling_time_s"]])
    rep.table(f"{axis}: linear prediction against a small MIL step ({math.degrees(size) if axis != 'z' else size:.3g}"
              f" {'deg' if axis != 'z' else 'm'})", ["controller", "rise lin", "rise MIL", "OS% lin", "OS% MIL",
                                                       "settle lin", "settle MIL"], rows)


# =================================================================================== open loop
def run_openloop_cmd(args) -> int:
    from .openloop import STUDIES, run_study

    af = resolve_airframe(args.airframe, args.motor_model)
    rep = Report(_report_dir(args, "analyze-open-loop"), f"fcuemu analyze open-loop: {af.name} (motor model {af.motor_model})")
    rep.text(f"Rotor-speed command steps of {args.delta:g} % of the hover speed from hover (no controller), "
             "through the replay path (`fcuemu replay`), against the hover linearisation. "
             + ("With the DC model the commands are armature voltages (V = V_max w_cmd / w_max)."
                if af.motor_model == "dc" else ""))
    plt = pyplot()
    rows = []
    rep.data = {"airframe": af.name, "motor_model": af.motor_model, "studies": {}}
    fig, axs = plt.subplots(len(STUDIES), 1, figsize=(9, 2.4 * len(STUDIES)), sharex=True)
    for a, s in zip(axs, STUDIES):
        r = run_study(af, s, args.delta, args.duration)
        sm = r["summary"]
        rows.append([s, r["output"], sm["unit"], sm.get("at_0.5s"), sm.get("linear_at_0.5s"), sm.get("at_1s"),
                     sm.get("linear_at_1s"), sm["linear_vs_replay_pct_first_0_5s"]])
        k = math.degrees if sm["unit"] == "deg" else (lambda v: v)
        a.plot(r["t"], [k(v) for v in r["y"]], label="replay (nonlinear plant)")
        a.plot(r["t"], [k(v) for v in r["y_linear"]], "--", label="hover linearisation")
        a.set_ylabel(f"{r['output']} ({sm['unit']})")
        a.set_title(f"{s}: commands {', '.join(f'{w:.0f}' for w in r['w_step'])} rad/s", fontsize=9)
        a.grid(True, alpha=0.3)
        rep.data["studies"][s] = {k_: v for k_, v in r.items() if k_ not in ("rows", "response")}
    axs[0].legend(fontsize=8)
    axs[-1].set_xlabel("time (s)")
    rep.table("Open-loop responses (change from the start; unstable, as seed 001 shows: no controller)",
              ["study", "output", "unit", "at 0.5 s", "linear 0.5 s", "at 1 s", "linear 1 s", "lin vs replay % (0.5 s)"], rows)
    rep.figure(fig, "open_loop.png", "open-loop responses")
    rep.write()
    return 0


# ======================================================================================= motor
def run_motor_cmd(args) -> int:
    from fcuemu.sim.airframe import load_airframe

    from .motor import study

    af = load_airframe(args.airframe)
    s = study(af)
    dc = s["dc"]
    rep = Report(_report_dir(args, "analyze-motor"), f"fcuemu analyze motor: {af.name}'s DC motor (seed 001)")
    rep.table("Constants (airframe file [motors.dc]; J = rotor_inertia_kg_m2, load kq w^2)",
              ["R ohm", "L H", "Ke V s/rad", "Kt N m/A", "b N m s/rad", "J kg m^2", "kq", "V_max V", "no-load w rad/s"],
              [[dc["resistance_ohm"], dc["inductance_h"], dc["ke_v_s_per_rad"], dc["kt_nm_per_a"],
                dc["friction_nm_s_per_rad"], s["rotor_inertia_kg_m2"], s["kq"], s["spin_up"]["v_max"],
                s["no_load_speed_rad_s"]]])
    rows = []
    for key, title in (("spin_up", "spin-up 0 -> hover"), ("small", "hover -> +10 %")):
        r = s[key]
        rows.append([title, r["v_from"], r["v_to"], r["tau_electrical_s"] * 1e3, r["tau_mechanical_s"] * 1e3,
                     r["ode_metrics"]["rise_time_s"], r["ode_metrics"]["settling_time_s"], r["steady_speed_rad_s"],
                     r["steady_vs_command_pct"], r["plant_vs_ode_pct"], r["lag_metrics"]["rise_time_s"],
                     r["lag_metrics"]["settling_time_s"]])
    rep.table("Voltage steps: DC motor (ODE reference; plant integrator error) against the first-order lag "
              f"(tau {af.motor_tau_s * 1e3:g} ms)",
              ["step", "V from", "V to", "tau_e ms", "tau_m ms", "rise s", "settle 2% s", "w_ss rad/s",
               "w_ss vs cmd %", "plant vs ODE %", "lag rise s", "lag settle s"], rows)
    rep.text(f"Static map: the DC model's steady speed departs from u w_max by at most "
             f"{s['static']['max_dev_pct_of_wmax']:.2f} % of w_max (exact at u = 0 and 1).")
    plt = pyplot()
    fig, axs = plt.subplots(3, 1, figsize=(9, 9))
    for key, a in (("spin_up", axs[0]), ("small", axs[1])):
        r = s[key]
        a.plot(r["t_fine"], r["ode_w"], "k", lw=2, label="DC ODE (Radau)")
        a.plot(r["t"], r["dc_w"], "o", ms=3, label="DC plant (4 ms steps)")
        a.plot(r["t"], r["lag_w"], "--", label=f"lag {af.motor_tau_s * 1e3:g} ms")
        a.set_ylabel("rotor speed (rad/s)")
        a2 = a.twinx()
        a2.plot(r["t_fine"], r["ode_i"], "r", lw=0.8, alpha=0.6)
        a2.set_ylabel("current (A)", color="r")
        a.set_title(f"{key}: {r['v_from']:.2f} -> {r['v_to']:.2f} V", fontsize=9)
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8, loc="lower right")
    st = s["static"]
    axs[2].plot(st["u"], st["w_dc"], label="DC steady state")
    axs[2].plot(st["u"], st["w_lag"], "--", label="lag model: u w_max")
    axs[2].set_xlabel("normalised command u (time axis above: s)")
    axs[2].set_ylabel("steady speed (rad/s)")
    axs[2].legend(fontsize=8)
    axs[2].grid(True, alpha=0.3)
    rep.figure(fig, "motor.png", "motor step responses")
    rep.data = s
    rep.write()
    return 0
