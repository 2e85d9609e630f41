"""RELIABILITY.md: the soak's figures, each beside the configuration and the command that measured it."""

from __future__ import annotations

import os
import subprocess


def _f(v, nd: int = 3) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "**no**"
    if isinstance(v, float):
        return f"{v:.{nd}g}" if abs(v) < 1e5 else f"{v:.0f}"
    return str(v)


def _rev() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=os.path.dirname(os.path.abspath(__file__))).stdout.strip() or "?"
    except OSError:
        return "?"


def markdown(res: dict, command: str, machine: str) -> str:
    L = ["# Reliability", "", f"<!-- written by `{command}` -->",
         f"Measured by `{command}` on {machine}, commit {_rev()}, in {res['wall_s']:.0f} s of wall time "
         f"(verdict: **{'pass' if res['ok'] else 'FAIL'}**). Each section says what was done and to what; "
         "`fcuemu soak --help` lists the knobs. Vehicles: `luukkonen`, lockstep, hovering at 5 m in AUTO.LOITER "
         "after an AUTO.TAKEOFF, sensor noise on; the fuzz and the flood run while it flies at speed 1.", ""]
    if "traffic" in res:
        L += ["## Fuzz and flood at each MAVLink port", "",
              "Fuzz: datagrams of 1 to 12 frames, a third random bytes (half with a start byte and a length), "
              "a third valid messages of every type of the common dialect with random fields (NaN, inf, extremes), "
              "a third bit-flipped, truncated or length-damaged valid frames, and spliced frames; commanding messages "
              "(commands, mode, parameter and mission writes, setpoints, manual control, signing) are addressed to "
              "another system, so the hover measures the parser and the loop rather than random orders. UDP fuzz is "
              "paced to keep the fcu's socket queue under 96 KiB (the frames reach the firmware rather than the "
              "kernel's drop counter); the flood is not paced. Altitude error: the largest |alt - 5 m| over the "
              "stretch, drift: the largest horizontal distance from where the stretch began, both from the sim's "
              "true state. Overruns: task runs over their budget (fcu/tasks.py) over the vehicle's whole life, of "
              "all task runs.", "",
              "| stretch | port | frames sent | rate /s | kernel dropped | fcu: valid msgs / bad stretches | "
              "alt error m | drift m | vehicle s | overruns / task runs | worst task us | sim re-sent steps | "
              "alive, answers |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in res["traffic"]:
            dropped = r.get("kernel_drops", r.get("kernel_refused"))
            if "kernel_refused" in r:
                dropped = f"{_f(dropped)} refused"
            L.append(f"| {r['phase']} | {r['port']} | {_f(r.get('frames'))} | {_f(r.get('rate'), 4)} | {_f(dropped)} | "
                     f"{_f(r.get('fcu_rx_msgs'))} / {_f(r.get('fcu_rx_bad'))} | {_f(r.get('alt_error_m'))} | "
                     f"{_f(r.get('drift_m'))} | {_f(r.get('vehicle_s'))} | {_f(r.get('overruns'))} / "
                     f"{_f(r.get('runs'))} | {_f(r.get('max_task_us'), 4)} | {_f(r.get('sim_resends'))} | "
                     f"{_f(r.get('alive'))}, {_f(r.get('answered'))} |")
        L += [""]
    if "signing" in res:
        s = res["signing"]
        L += ["## Signing: forged commands", "",
              "A vehicle started with `--signing-key`; at one link, COMMAND_LONG REQUEST_MESSAGE (each answered "
              "at once with a COMMAND_ACK when accepted) in batches: signed with the key (the control), unsigned, "
              "signed with another key, and the control's frames replayed byte for byte; the ACKs of each batch "
              f"are counted (the signed batches are sent at most {s['window']} commands ahead of their answers, "
              "which would overflow the client's socket queue otherwise).", "",
              "| batch | sent | answered |", "|---|---|---|"]
        for name, b in s["batches"].items():
            L.append(f"| {name} | {b['sent']} | {b['answered']} |")
        L += ["", f"**{s['forged_accepted']} of {s['forged']} forged commands accepted** "
                  f"({s['forged_wall_s']:.1f} s to send them); vehicle alive after: {_f(s['alive'])}.", ""]
    if "faults" in res:
        f = res["faults"]
        L += ["## Processes killed and frozen", "",
              "Each cycle starts a real `fcuemu sitl --instance auto --speed 1 --peer-timeout 1` (with `--link "
              "serial` for the vserial victim), waits 0.05 to 1.5 s after it is ready, then SIGKILLs one process, "
              "or SIGSTOPs it for 0.05 to 0.5 s (to be ridden out) or 3 to 6 s (longer than the peer timeout), then "
              "SIGCONT. Required: a lost child ends the run with status 3 naming who exited; a killed launcher "
              "takes its children along; a short freeze changes nothing (the run goes on, then stops cleanly); "
              "every process gone within 10 s; no traceback on any stderr. End: seconds from the fault (the SIGKILL "
              "or the SIGSTOP; for a freeze ridden out, the SIGTERM that ends the run) until every process was "
              "gone.", "",
              "| process, fault | cycles | as required | ridden out | tracebacks | longest end s |",
              "|---|---|---|---|---|---|"]
        for name, p in f["pairs"].items():
            L.append(f"| {name} | {p['cycles']} | {p['ok']} | {p['ridden_out']} | {p['tracebacks']} | "
                     f"{_f(p['max_end_s'])} |")
        L += [""]
    if "writes" in res:
        w = res["writes"]
        L += ["## Writes interrupted", "", "kill -9 at a random moment (the files are checked afterwards):", "",
              "| what | cycles | as required | figures |", "|---|---|---|---|"]
        for name, r in w.items():
            if name == "full disk":
                continue
            figures = {"parameters": lambda r: f"{r['sets']} sets echoed before the kills; each file loads and "
                                              "holds the last echoed value (or the one in flight); logs read back",
                       "keys": lambda r: f"{r['keys']} keys confirmed before the kills; each signing file loads and "
                                         "holds the last confirmed key (or the one in flight)",
                       "missions": lambda r: f"{r['whole']} files whole, the rest absent (never torn); "
                                             f"{r['stray_temp_files']} stray temporary files"}[name](r)
            L.append(f"| {name} | {r['cycles']} | {_f(r['ok'])} | {figures} |")
        if "full disk" in w:
            fd = w["full disk"]
            L += ["", f"A full disk ({fd['mode']}, filled to the last byte under a running vehicle):", "",
                  "| case | as required | detail |", "|---|---|---|"]
            for name, r in fd["rows"].items():
                detail = "; ".join(f"{k} {v}" for k, v in r.items() if k != "ok")
                L.append(f"| {name} | {_f(r['ok'])} | {detail or '-'} |")
        L += [""]
    L += ["## Bad input", "",
          "Every `fcuemu` subcommand and `gcs` checks its options and files before it starts anything: one line "
          "on stderr naming the field (with a \"did you mean\" where one is close), exit 2 (`gcs`: 64 usage, "
          "5 file), never a traceback. The tables of cases are the tests: `tests/tools/test_bad_inputs.py` "
          "and `tests/groundstation/test_gcs_bad_inputs.py`.", "",
          "## Lockstep under re-sent steps", "",
          "A step the fcu does not answer within 100 ms (a stalled or loaded process) is sent again by the sim. "
          "The fcu answers a repeated sample from its cache without running the tick again and drops the GPS "
          "and battery samples that came with it a second time, so a run with re-sent steps is bit for bit the "
          "run without: `tests/system/test_lockstep.py` stalls the fcu on purpose, and the campaign test compares "
          "every run of the local and the Ray engine.", ""]
    return "\n".join(L)
