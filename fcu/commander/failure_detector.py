"""PX4's failure detector, the attitude part (FD_FAIL_R / FD_FAIL_P): a vehicle that tips over.

Pure: no I/O, no clock. While armed, roll beyond FD_FAIL_R for FD_FAIL_R_TTRI seconds (pitch: FD_FAIL_P,
FD_FAIL_P_TTRI) sets the roll (pitch) failure bit, as PX4's FailureDetector does from the attitude
estimate; the bits clear when the attitude is back within its limits (and on disarming). What the
commander does with them is PX4's Commander logic (commander.py `_failure_detector`): within
COM_LKDOWN_TKO after takeoff a lockdown (motors off), later a flight termination unless the circuit
breaker CBRK_FLIGHTTERM (PX4's default 121212) disables it; always a STATUSTEXT.
"""

from __future__ import annotations

from math import radians

ROLL, PITCH = 1, 2  # PX4 failure_detector_status bits (FAILURE_ROLL, FAILURE_PITCH)
CBRK_FLIGHTTERM_KEY = 121212


class FailureDetector:
    def __init__(self, params):
        self.params = params
        self.status = 0
        self._roll_since_us = None
        self._pitch_since_us = None

    def update(self, t_us: int, est, armed: bool) -> int:
        """The failure bits now (ROLL | PITCH) for the attitude estimate `est`."""
        if not armed or not est.attitude_valid:
            self._roll_since_us = self._pitch_since_us = None
            self.status = 0
            return 0
        p = self.params
        self._roll_since_us, roll = _timed(t_us, abs(est.roll_rad) > radians(p["FD_FAIL_R"]), self._roll_since_us,
                                           p["FD_FAIL_R_TTRI"])
        self._pitch_since_us, pitch = _timed(t_us, abs(est.pitch_rad) > radians(p["FD_FAIL_P"]),
                                             self._pitch_since_us, p["FD_FAIL_P_TTRI"])
        self.status = (ROLL if roll else 0) | (PITCH if pitch else 0)
        return self.status


def _timed(t_us: int, beyond: bool, since_us, ttri_s: float):
    if not beyond:
        return None, False
    since_us = t_us if since_us is None else since_us
    return since_us, t_us - since_us >= ttri_s * 1e6


def describe(status: int) -> str:
    return " and ".join(n for bit, n in ((ROLL, "roll"), (PITCH, "pitch")) if status & bit)


def flight_termination_enabled(params) -> bool:
    return params["CBRK_FLIGHTTERM"] != CBRK_FLIGHTTERM_KEY
