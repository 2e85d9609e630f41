"""Command results: the MAV_RESULT values, so the MAVLink layer can ack without translation."""

from __future__ import annotations

from dataclasses import dataclass

ACCEPTED = 0
TEMPORARILY_REJECTED = 1
DENIED = 2
UNSUPPORTED = 3
FAILED = 4
IN_PROGRESS = 5

NAMES = {ACCEPTED: "ACCEPTED", TEMPORARILY_REJECTED: "TEMPORARILY_REJECTED", DENIED: "DENIED",
         UNSUPPORTED: "UNSUPPORTED", FAILED: "FAILED", IN_PROGRESS: "IN_PROGRESS"}


@dataclass(frozen=True, slots=True)
class CommandResult:
    code: int
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.code == ACCEPTED


OK = CommandResult(ACCEPTED)


def denied(reason: str) -> CommandResult:
    return CommandResult(DENIED, reason)


def rejected(reason: str) -> CommandResult:
    return CommandResult(TEMPORARILY_REJECTED, reason)
