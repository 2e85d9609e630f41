"""A flight mode on its own: a real ModeContext over a bus whose topics the test sets."""

import dataclasses

import pytest

from fcuemu.fcu.estimator.geo import LocalFrame
from fcuemu.fcu.mission.fence import FenceStore
from fcuemu.fcu.mission.rally import RallyStore
from fcuemu.fcu.mission.store import MissionStore
from fcuemu.fcu.modes.context import CruiseSpeed, ModeContext
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.topics import Bus, Estimate, Home

HOME = (47.397742, 8.545594, 488.0)


class Ctx:
    """The context a mode gets, plus helpers to place the vehicle and read what the mode said."""

    def __init__(self):
        self.bus = Bus()
        self.params = ParamRegistry()
        self.mission = MissionStore()
        self.rally = RallyStore()
        self.events = []
        self.t_us = 0  # vehicle time the last fly() ended at
        self.ctx = ModeContext(self.bus, self.params, self.mission, LocalFrame(), CruiseSpeed(self.params),
                               lambda sev, text: self.events.append(text), FenceStore(), self.rally)
        self.place((0.0, 0.0, 0.0))
        self.bus.home = Home(True, HOME[0], HOME[1], HOME[2], (0.0, 0.0, 0.0), 0.0, 1)

    def place(self, pos, vel=(0.0, 0.0, 0.0), yaw=0.0, *, landed=False, local=True):
        import math

        self.bus.estimate = Estimate(time_us=0, q_wxyz=(math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)), yaw_rad=yaw,
                                     pos_ned_m=tuple(pos), vel_ned_m_s=tuple(vel), ref_lat_deg=HOME[0],
                                     ref_lon_deg=HOME[1], ref_alt_amsl_m=HOME[2], attitude_valid=True,
                                     local_valid=local, global_valid=local, dist_bottom_m=max(0.0, -pos[2]))
        self.bus.vehicle_status = dataclasses.replace(self.bus.vehicle_status, landed=landed, armed=True)

    def fly(self, mode, seconds, dt=0.02, follow=True, track=None):
        """Run the mode for `seconds`; with `follow`, the vehicle sits on each position setpoint (a perfect
        position controller; an axis commanded by velocity alone moves at that velocity), so a mode's own
        progress logic runs as in flight. `track(t_s)` is called before each tick (to move a target)."""
        sp = None
        t = self.t_us
        for _ in range(int(round(seconds / dt))):
            t += int(dt * 1e6)
            if track is not None:
                track(t / 1e6)
            sp = mode.update(t, dt)
            if follow and hasattr(sp, "pos_ned_m"):
                e = self.bus.estimate
                pos = tuple(p if p == p else q + (v * dt if v == v else 0.0)
                            for p, q, v in zip(sp.pos_ned_m, e.pos_ned_m, sp.vel_ned_m_s))
                vel = tuple(v if v == v else 0.0 for v in sp.vel_ned_m_s)
                yaw = sp.yaw_rad if sp.yaw_rad == sp.yaw_rad else e.yaw_rad
                self.bus.estimate = dataclasses.replace(e, pos_ned_m=pos, vel_ned_m_s=vel, yaw_rad=yaw,
                                                        dist_bottom_m=max(0.0, -pos[2]))
            if mode.completed:
                break
        self.t_us = t
        return sp


@pytest.fixture
def ctx():
    return Ctx()

