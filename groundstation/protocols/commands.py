"""The command protocol, client side: COMMAND_LONG / COMMAND_INT with retransmission and the ACK.

A command is sent, then retransmitted (COMMAND_LONG with confirmation + 1) when no
COMMAND_ACK for it arrives within `per_try_s`; IN_PROGRESS extends the wait without
retransmitting. The STATUSTEXTs the vehicle sends during the exchange are kept: PX4
explains a refusal that way ("Arming denied: ..."), so a refused command can say why.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from ..link.connection import Link

NAN = math.nan
RESULT_NAMES = {k: v.name.replace("MAV_RESULT_", "") for k, v in mavlink.enums["MAV_RESULT"].items()
                if not v.name.endswith("ENUM_END")}
ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
IN_PROGRESS = mavlink.MAV_RESULT_IN_PROGRESS


def command_name(cmd: int) -> str:
    e = mavlink.enums["MAV_CMD"].get(cmd)
    return e.name.replace("MAV_CMD_", "") if e is not None else str(cmd)


@dataclass
class CommandOutcome:
    command: int
    result: int | None  # None: no answer at all
    progress: int = 0
    result_param2: int = 0
    attempts: int = 0
    elapsed_s: float = 0.0
    texts: list = field(default_factory=list)  # StatusText received during the exchange

    @property
    def ok(self) -> bool:
        return self.result == ACCEPTED

    @property
    def result_name(self) -> str:
        if self.result is None:
            return "NO_ANSWER"
        return RESULT_NAMES.get(self.result, str(self.result))

    @property
    def reason(self) -> str | None:
        """The vehicle's explanation: its most severe STATUSTEXT during the exchange."""
        if not self.texts:
            return None
        worst = min(t.severity for t in self.texts)
        return [t.text for t in self.texts if t.severity == worst][-1]

    def to_dict(self) -> dict:
        return {"command_id": self.command, "command_name": command_name(self.command), "result": self.result,
                "result_name": self.result_name, "attempts": self.attempts, "elapsed_s": round(self.elapsed_s, 3),
                "reason": self.reason, "statustexts": [t.text for t in self.texts]}


class CommandClient:
    def __init__(self, link: Link, per_try_s: float = 1.0, retries: int = 3, in_progress_s: float = 30.0):
        self.link = link
        self.per_try_s = per_try_s
        self.retries = retries
        self.in_progress_s = in_progress_s

    def _target(self) -> tuple[int, int]:
        v = self.link.vehicle
        return v.sysid, v.compid

    def long(self, command: int, p1=NAN, p2=NAN, p3=NAN, p4=NAN, p5=NAN, p6=NAN, p7=NAN) -> CommandOutcome:
        ts, tc = self._target()

        def build(attempt):
            return mavlink.MAVLink_command_long_message(ts, tc, command, min(attempt, 255), p1, p2, p3, p4, p5, p6, p7)

        return self._exchange(command, build)

    def int(self, command: int, frame: int, p1=NAN, p2=NAN, p3=NAN, p4=NAN, x: int = 0, y: int = 0,
            z: float = NAN) -> CommandOutcome:
        ts, tc = self._target()

        def build(attempt):
            return mavlink.MAVLink_command_int_message(ts, tc, frame, command, 0, 0, p1, p2, p3, p4, x, y, z)

        return self._exchange(command, build)

    def _exchange(self, command: int, build) -> CommandOutcome:
        link = self.link
        sysid = link.target
        texts, stop_texts = link.collect_texts(sysid)
        out = CommandOutcome(command, None)
        t0 = time.monotonic()
        try:
            with link.subscribe({"COMMAND_ACK"}, sysid) as sub:
                attempt = 0
                ack = None
                while ack is None and attempt <= self.retries:
                    link.send(build(attempt))
                    attempt += 1
                    deadline = time.monotonic() + self.per_try_s
                    while True:
                        m = sub.get(deadline - time.monotonic())
                        if m is None:
                            link.check_alive()
                            if link.error:
                                break
                            if time.monotonic() >= deadline:
                                break
                            continue
                        if m.command != command:
                            continue
                        tgt = getattr(m, "target_system", 0)
                        if tgt not in (0, link.source_system):
                            continue  # an answer to another ground station
                        if m.result == IN_PROGRESS:
                            out.progress = getattr(m, "progress", 0)
                            deadline = max(deadline, time.monotonic() + self.in_progress_s)
                            continue
                        ack = m
                        break
                    if link.error:
                        break
                out.attempts = attempt
                if ack is not None:
                    out.result = ack.result
                    out.progress = getattr(ack, "progress", 0)
                    out.result_param2 = getattr(ack, "result_param2", 0)
                    if ack.result != ACCEPTED:
                        # PX4 sends the reason as STATUSTEXT around the ACK: give it a moment.
                        link.wait_for(lambda: bool(texts), 0.3)
        finally:
            stop_texts()
            out.elapsed_s = time.monotonic() - t0
        out.texts = list(texts)
        return out

    # -- helpers for what a ground station asks often ---------------------------------------------
    def fetch_message(self, msg_type: str, msg_id: int, timeout: float = 2.0, tries: int = 2):
        """Ask for one message (MAV_CMD_REQUEST_MESSAGE) and return it, or None. Returns as soon as the
        message arrives (the ACK may come after it); a refusing ACK ends the wait early."""
        link = self.link
        ts, tc = self._target()
        refused = object()
        sent = [0]  # copies sent: the confirmation field of the next

        def send():
            link.send(mavlink.MAVLink_command_long_message(ts, tc, mavlink.MAV_CMD_REQUEST_MESSAGE, sent[0],
                                                           float(msg_id), NAN, NAN, NAN, NAN, NAN, 0.0))
            sent[0] += 1

        def accept(m):
            if m.get_type() == msg_type:
                return m
            if m.command == mavlink.MAV_CMD_REQUEST_MESSAGE and m.result not in (ACCEPTED, IN_PROGRESS):
                return refused
            return None

        with link.subscribe({msg_type, "COMMAND_ACK"}, link.target) as sub:
            got = link.ask(sub, send, accept, tries, timeout / max(1, tries))
        return None if got is refused else got
