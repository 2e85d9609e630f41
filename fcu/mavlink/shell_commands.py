"""The MAVLink shell's commands (PX4's nsh / pxh commands of the same names, with the output they print).

    help                         the commands
    ver [all|hw|git|os]          what runs here
    param show [PATTERN]         parameters (PATTERN: a prefix or a wildcard, e.g. MPC_*), PX4's `param show` lines
    param set NAME VALUE         set one (refused values say why)
    commander status             arming, mode, landed state, failsafe, pre-arm failures
    commander arm [-f] | disarm [-f] | takeoff | land
    listener TOPIC               the latest instance of a topic: PX4 names (vehicle_attitude, sensor_combined, ...)
                                 or the firmware's own (estimate, vehicle_status, ...)
    top                          the task table with each task's execution statistics (PX4's `top once`)
    exit                         close the shell

Everything acts through what a MAVLink client could use too (the parameter registry, the
commander's requests with their results), never around it.
"""

from __future__ import annotations

import fnmatch
import platform
import shlex
from dataclasses import dataclass, fields, is_dataclass

from ..logger import topics as logged
from ..params import ParamError

NAMES = "help ver param commander listener top exit".split()


@dataclass
class ShellEnv:
    fw: object                 # the Firmware: bus, params, commander
    sysid: int
    airframe: str
    version: str               # e.g. "1.15.0"
    scheduler: object = None   # callable -> the Scheduler (for `top`)
    context: object = None     # logger.topics.Context, for `listener` of PX4 topics


def _help(env, args):
    return "Builtin Apps:\n" + "\n".join(f"  {n}" for n in NAMES)


def _ver(env, args):
    what = args[0] if args else "all"
    lines = {"hw": "HW arch: FCUEMU_SITL", "git": f"FW git-hash: fcuemu {env.version}",
             "os": f"OS: {platform.system()} {platform.release()}"}
    if what == "all":
        return "\n".join([lines["hw"], f"HW type: {env.airframe}", lines["git"], f"FW version: {env.version}",
                          lines["os"], f"Build datetime: -", f"Toolchain: CPython {platform.python_version()}",
                          f"MAVLink system id: {env.sysid}"])
    if what in lines:
        return lines[what]
    return "usage: ver {all|hw|git|os}"


def _fmt(value) -> str:
    return f"{value:.4f}" if isinstance(value, float) else str(value)


def _param(env, args):
    p = env.fw.params
    if not args or args[0] not in ("show", "set"):
        return "usage: param show [PATTERN] | param set NAME VALUE"
    if args[0] == "show":
        pattern = args[1] if len(args) > 1 else "*"
        if not any(ch in pattern for ch in "*?["):
            pattern += "*"
        names = [n for n in p.names() if fnmatch.fnmatchcase(n, pattern.upper())]
        changed = p.changed()
        out = ["Symbols: x = used, + = saved, * = unsaved"]
        for n in names:
            out.append(f"x{'+' if n in changed else ' '} {n} [{p.index(n)},{p.index(n)}] : {_fmt(p[n])}")
        out.append(f"\n {len(names)}/{len(p)} parameters used.")
        return "\n".join(out)
    if len(args) != 3:
        return "usage: param set NAME VALUE"
    name, text = args[1].upper(), args[2]
    if name not in p:
        return f"ERROR: Parameter {name} not found."
    old = p[name]
    try:
        value = int(text, 0) if p.defs[name].type == "INT32" else float(text)
        new = p.set(name, value)
    except (ValueError, ParamError) as e:
        return f"ERROR: {e}"
    return f"{name}: curr: {_fmt(old)} -> new: {_fmt(new)}"


def _commander(env, args):
    c = env.fw.commander
    t = env.fw.time_us
    if not args:
        return "usage: commander {status|arm [-f]|disarm [-f]|takeoff|land}"
    sub, force = args[0], "-f" in args[1:]
    if sub == "status":
        vs = env.fw.bus.vehicle_status
        failures = ", ".join(c.check_failures) or "none"
        return "\n".join([f"arming state: {'ARMED' if vs.armed else 'STANDBY'}", f"nav state: {vs.mode_name}",
                          f"landed: {vs.landed} (MAV_LANDED_STATE {vs.landed_state})",
                          f"failsafe: {vs.failsafe or 'none'}", f"pre-arm checks: {'pass' if vs.prearm_ok else 'fail'}"
                          f" ({failures})", f"vehicle time: {t / 1e6:.3f} s"])
    if sub == "arm":
        r = c.request_arm(t, force)
    elif sub == "disarm":
        r = c.request_disarm(t, force)
    elif sub == "land":
        r = c.land(t)
    elif sub == "takeoff":  # PX4's `commander takeoff` arms first
        r = c.request_arm(t, force) if not c.armed else None
        if r is None or r.ok:
            r = c.takeoff(t)
    else:
        return f"commander: unknown command {sub!r}"
    return "" if r.ok else (r.reason or f"{sub} refused")


def _value(v):
    if isinstance(v, float):
        return f"{v:.5f}"
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return str(v)


def _listener(env, args):
    if not args:
        return "usage: listener TOPIC"
    name = args[0]
    bus = env.fw.bus
    topic = logged.BY_NAME.get(name)
    t = env.fw.time_us
    if topic is not None:
        rec = logged.record(topic, getattr(bus, topic.slot), t, env.context)
        if rec is None:
            return f"never published: {name}"
        body = rec
    elif name in type(bus).__slots__:
        obj = getattr(bus, name)
        if obj is None:
            return f"never published: {name}"
        body = {f.name: getattr(obj, f.name) for f in fields(obj)} if is_dataclass(obj) else {"value": obj}
    else:
        known = ", ".join(sorted(set(logged.BY_NAME) | set(type(bus).__slots__)))
        return f"listener: unknown topic {name!r} (topics: {known})"
    stamp = body.get("timestamp", body.get("time_us", t))
    lines = [f"\nTOPIC: {name}", f" {name}"]
    if isinstance(stamp, int):
        lines.append(f"    timestamp: {stamp} ({max(0, t - stamp) / 1e6:.6f} seconds ago)")
    for k, v in body.items():
        if k not in ("timestamp", "time_us"):
            lines.append(f"    {k}: {_value(v)}")
    return "\n".join(lines)


def _top(env, args):
    sched = env.scheduler() if env.scheduler is not None else None
    if sched is None:
        return "top: no scheduler"
    return (f"Processes: {len(sched.tasks)} tasks, {sched.ticks} ticks at {sched.tick_rate_hz:g} Hz "
            f"(times in us)\n" + sched.format_report())


COMMANDS = {"help": _help, "ver": _ver, "param": _param, "commander": _commander, "listener": _listener,
            "top": _top}


def run_line(env, line: str) -> str:
    """One command line -> its output (no prompt)."""
    try:
        words = shlex.split(line)
    except ValueError as e:
        return f"nsh: {e}"
    if not words:
        return ""
    cmd, args = words[0], words[1:]
    if cmd == "exit":
        return ""
    fn = COMMANDS.get(cmd)
    if fn is None:
        return f"nsh: {cmd}: command not found"
    try:
        return fn(env, args)
    except Exception as e:  # noqa: BLE001 - a command's bug must never take the vehicle down
        return f"{cmd}: error: {type(e).__name__}: {e}"
