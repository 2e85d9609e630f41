"""OFFBOARD: follow the setpoints a companion computer streams (position / velocity / acceleration / yaw).

Entering requires a setpoint stream already flowing (newer than COM_OF_LOSS_T, vehicle
time) and, for position / velocity setpoints, a local position (as PX4's offboard check);
the commander's failsafe watches the stream while we are in the mode. Attitude and
body-rate targets (SET_ATTITUDE_TARGET) bypass the position controller.
"""

from __future__ import annotations

from ..topics import TrajectorySetpoint
from .base import Mode


class Offboard(Mode):
    name = "OFFBOARD"
    needs_offboard = True
    can_arm = True

    @property
    def needs_local(self) -> bool:  # type: ignore[override]
        """A local position only for position / velocity / acceleration setpoints: an attitude or
        rates stream flies without one (PX4's offboard check)."""
        sp = self.ctx.offboard.setpoint
        return sp is None or isinstance(sp, TrajectorySetpoint)

    def enter(self, t_us: int) -> None:
        self.last = self.hold_here(t_us)

    @property
    def position_controlled(self) -> bool:  # type: ignore[override]
        return isinstance(self.ctx.offboard.setpoint, TrajectorySetpoint)

    def update(self, t_us: int, dt: float):
        sp = self.ctx.offboard.setpoint
        if sp is None:
            return self.last
        self.last = sp
        return sp
