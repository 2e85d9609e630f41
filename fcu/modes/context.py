"""What a flight mode sees and may do: the bus's topics, parameters, the mission, fence and rally
points, the local frame, events.

A mode gets this narrow context instead of the whole firmware. It reads topics (estimate,
home, pilot, offboard and follow-target input, the commander's status), publishes what it
flies where a message reports it (the orbit), converts between lat/lon/alt and
the local frame, flies at the cruise speed, reports events, and marks itself completed
(`Mode.completed`); the commander then switches to the mode's `then`.
"""

from __future__ import annotations


class CruiseSpeed:
    """The horizontal speed of the auto modes: MPC_XY_CRUISE, unless DO_CHANGE_SPEED set another
    (capped at MPC_XY_VEL_MAX). `version` counts the changes, so a leg in flight picks one up."""

    __slots__ = ("_params", "_override", "version")

    def __init__(self, params):
        self._params = params
        self._override = None
        self.version = 0

    def get(self) -> float:
        return self._override if self._override is not None else self._params["MPC_XY_CRUISE"]

    def set(self, speed_m_s: float | None) -> None:
        """A new cruise speed (None or <= 0: back to MPC_XY_CRUISE)."""
        self._override = (None if speed_m_s is None or speed_m_s <= 0
                          else min(speed_m_s, self._params["MPC_XY_VEL_MAX"]))
        self.version += 1


class ModeContext:
    __slots__ = ("bus", "params", "mission", "fence", "rally", "frame", "cruise", "event")

    def __init__(self, bus, params, mission, frame, cruise: CruiseSpeed, event, fence=None, rally=None):
        self.bus = bus
        self.params = params
        self.mission = mission  # fcu/mission/store.py: the stored mission and its progress
        self.fence = fence      # fcu/mission/fence.py FenceStore (the commander enforces it)
        self.rally = rally      # fcu/mission/rally.py RallyStore (return mode's safe points)
        self.frame = frame      # fcu/estimator/geo.py LocalFrame
        self.cruise = cruise
        self.event = event      # event(severity, text): a STATUSTEXT for the ground

    @property
    def estimate(self):
        return self.bus.estimate

    @property
    def home(self):
        return self.bus.home

    @property
    def manual(self):
        return self.bus.manual_control

    @property
    def obstacle_distance(self):
        """The range sensor's sectors (topics.ObstacleDistance): collision prevention."""
        return self.bus.obstacle_distance

    @property
    def offboard(self):
        return self.bus.offboard_setpoint

    @property
    def follow_target(self):
        """The latest FOLLOW_TARGET report (topics.FollowTargetSample)."""
        return self.bus.follow_target

    def publish_orbit_status(self, status) -> None:
        """The orbit being flown (topics.OrbitStatus), for ORBIT_EXECUTION_STATUS; the navigator task publishes it."""
        self.bus.orbit_status = status

    @property
    def landed(self) -> bool:
        return self.bus.vehicle_status.landed

    def ref_alt_amsl_m(self) -> float:
        return self.bus.estimate.ref_alt_amsl_m

    def to_local(self, lat_deg: float, lon_deg: float, alt_amsl_m: float):
        return self.frame.to_local(self.bus.estimate, lat_deg, lon_deg, alt_amsl_m)

    def to_global(self, ned):
        return self.frame.to_global(self.bus.estimate, ned)
