"""The land detector's in-air decision: climbing, risen, or armed under thrust and moving as nothing on the ground."""

import math

from fcuemu.fcu.commander.land_detector import LandDetector
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.topics import Estimate


def _est(vd=0.0, rates=(0.0, 0.0, 0.0), z=0.0):
    return Estimate(pos_ned_m=(0.0, 0.0, z), vel_ned_m_s=(0.0, 0.0, vd), rates_frd_rad_s=rates, local_valid=True)


def test_armed_on_the_ground_at_hover_thrust_stays_landed_until_it_moves():
    p = ParamRegistry()
    ld = LandDetector(p)
    hover = p["MPC_THR_HOVER"]
    assert ld.update(0, False, _est(), 0.0)
    assert ld.update(20_000, True, _est(), hover)               # spooled up, still: on the ground
    assert not ld.update(40_000, True, _est(z=-0.4), hover)     # risen 0.4 m


def test_armed_in_flight_tumbling_or_sinking_is_in_the_air_at_once():
    p = ParamRegistry()
    hover = p["MPC_THR_HOVER"]
    for est in (_est(rates=(math.radians(100), 0.0, 0.0)), _est(vd=1.0)):
        ld = LandDetector(p)
        ld.update(0, False, est, 0.0)
        assert not ld.update(4000, True, est, hover)
    ld = LandDetector(p)
    ld.update(0, False, _est(rates=(math.radians(100), 0.0, 0.0)), 0.0)
    assert ld.update(4000, True, _est(rates=(math.radians(100), 0.0, 0.0)), 0.0)  # no thrust: not flying
