"""OFFBOARD: follow the setpoints a companion computer streams (position / velocity / acceleration / yaw).

Entering requires a setpoint stream already flowing (newer than COM_OF_LOSS_T, vehicle
time); the commander's failsafe watches the stream while we are in the mode. Attitude
and body-rate targets (SET_ATTITUDE_TARGET) bypass the position controller.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..topics import TrajectorySetpoint
from .base import Mode


@dataclass(slots=True)
class OffboardInput:
    """The latest external setpoint and when it came (vehicle time)."""

    time_us: int = -1
    count: int = 0
    setpoint: object = None  # TrajectorySetpoint, or an attitude/rates setpoint

    def put(self, t_us: int, setpoint) -> None:
        self.time_us = t_us
        self.count += 1
        self.setpoint = setpoint

    def fresh(self, t_us: int, timeout_s: float) -> bool:
        return self.time_us >= 0 and (t_us - self.time_us) <= timeout_s * 1e6


class Offboard(Mode):
    name = "OFFBOARD"
    needs_local = True
    needs_offboard = True
    can_arm = True

    def enter(self, t_us: int) -> None:
        self.last = self.hold_here(t_us)

    @property
    def position_controlled(self) -> bool:  # type: ignore[override]
        return isinstance(self.fw.offboard.setpoint, TrajectorySetpoint)

    def update(self, t_us: int, dt: float):
        sp = self.fw.offboard.setpoint
        if sp is None:
            return self.last
        self.last = sp
        return sp
