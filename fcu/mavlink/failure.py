"""MAV_CMD_INJECT_FAILURE (PX4's failure injection): the gate, the checks, and where each failure lives.

param1 = FAILURE_UNIT, param2 = FAILURE_TYPE, param3 = instance (0 = all), MAVLink's numbers. As PX4:
DENIED while SYS_FAILURE_EN is 0 (PX4 acks that silently; we also say why). Then every pair is either
applied or refused, never accepted and ignored:
- unknown unit or type numbers, a negative instance, or an instance that does not exist: DENIED;
- a known pair nobody models: UNSUPPORTED;
- a sensor, battery or motor failure: relayed to the simulator, where the part fails
  (`iolib.wire.SIM_FAILURES`, sim/faults.py); the simulator's ack is the answer;
- rc signal / mavlink signal: applied here, on the firmware's inputs and links (`fw.link_failures`,
  fcu/core.py's `LinkFailures`).
FAILURE_TYPE_OK clears. Each refusal comes with its reason (a STATUSTEXT), each failure applied is
announced ("Failure injected: gps off").

The same `decide` serves the fcu process and in-process MIL runs, so both apply the same failures.
"""

from __future__ import annotations

from dataclasses import dataclass

from fcuemu.iolib.wire import FAILURE_TYPES, FAILURE_UNITS, FCU_FAILURES, SIM_FAILURES

from ..commander.result import OK, CommandResult, UNSUPPORTED, denied

UNIT_NAMES = {v: k for k, v in FAILURE_UNITS.items()}
TYPE_NAMES = {v: k for k, v in FAILURE_TYPES.items()}
TYPE_OK, TYPE_OFF = FAILURE_TYPES["ok"], FAILURE_TYPES["off"]
RC_SIGNAL, MAVLINK_SIGNAL, MOTOR = (FAILURE_UNITS[k] for k in ("rc_signal", "mavlink_signal", "motor"))
APPLIED = SIM_FAILURES | FCU_FAILURES
APPLIED_UNITS = {u for u, _ in APPLIED}


@dataclass(frozen=True)
class Decision:
    result: CommandResult            # the answer, unless `sim` is set (then the simulator's ack is)
    sim: tuple | None = None         # (unit, type, instance) to apply in the simulator
    text: str = ""                   # what was injected, announced when applied


def _int(x: float) -> int:
    return -1 if x != x else int(round(x))


def describe(unit: int, ftype: int, instance: int) -> str:
    what = f"{UNIT_NAMES.get(unit, unit)} {TYPE_NAMES.get(ftype, ftype)}"
    return what if instance == 0 else f"{what} (instance {instance})"


def decide(fw, c, n_links: int) -> Decision:
    """What to do with the MAV_CMD_INJECT_FAILURE `c` on firmware `fw` with `n_links` ground links."""
    if fw.params["SYS_FAILURE_EN"] != 1:
        return Decision(denied("Failure injection disabled: set SYS_FAILURE_EN to 1"))
    unit, ftype, instance = _int(c.param1), _int(c.param2), _int(c.param3)
    if unit not in UNIT_NAMES:
        return Decision(denied(f"Failure injection denied: unknown failure unit {unit}"))
    if ftype not in TYPE_NAMES:
        return Decision(denied(f"Failure injection denied: unknown failure type {ftype}"))
    what = describe(unit, ftype, instance)
    if (ftype != TYPE_OK and (unit, ftype) not in APPLIED) or (ftype == TYPE_OK and unit not in APPLIED_UNITS):
        return Decision(CommandResult(UNSUPPORTED, f"Failure injection: {what} not supported"))
    if unit == MAVLINK_SIGNAL and n_links == 0:
        return Decision(CommandResult(UNSUPPORTED, "Failure injection: no ground links to fail"))
    count = (int(fw.params["CA_ROTOR_COUNT"]) if unit == MOTOR else n_links if unit == MAVLINK_SIGNAL else 1)
    if not 0 <= instance <= count:
        return Decision(denied(f"Failure injection denied: no {UNIT_NAMES[unit]} instance {instance} "
                               f"(1..{count}, 0 = all)"))
    if unit == RC_SIGNAL:
        fw.link_failures.rc_signal_lost = ftype == TYPE_OFF
        return Decision(OK, text=what)
    if unit == MAVLINK_SIGNAL:
        lost = fw.link_failures.mavlink_lost
        links = set(range(n_links)) if instance == 0 else {instance - 1}
        if ftype == TYPE_OFF:
            lost |= links
        else:
            lost -= links
        return Decision(OK, text=what)
    return Decision(OK, sim=(unit, ftype, instance), text=what)


def announce(fw, d: Decision, code: int) -> None:
    """Say what an accepted injection did (PX4 logs "CMD_INJECT_FAILURE, ..."), as a warning."""
    if code == OK.code and d.text:
        fw.event(4, f"Failure injected: {d.text}")
