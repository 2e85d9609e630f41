"""PX4's takeoff handling as a pure state machine (fcu/control/takeoff.py)."""

import math

from fcuemu.fcu.control import takeoff
from fcuemu.fcu.control.takeoff import DISARMED, FLIGHT, GROUND, step, wants_to_fly

NAN = math.nan


def _step(state, since, *, armed=True, now=100, landed=True, touched_down=False, wants=False):
    return step(state, since, armed=armed, now_armed_since_us=now, landed=landed, touched_down=touched_down,
                wants=wants)


def test_disarmed_stays_disarmed_and_resets_once():
    assert _step(FLIGHT, 100, armed=False) == (DISARMED, -1, True)
    assert _step(DISARMED, -1, armed=False) == (DISARMED, -1, False)


def test_arming_on_the_ground_idles_with_controllers_reset_until_the_setpoint_climbs():
    assert _step(DISARMED, -1) == (GROUND, 100, True)
    assert _step(GROUND, 100) == (GROUND, 100, True)  # every idle tick keeps the integrators at zero
    assert _step(GROUND, 100, wants=True) == (FLIGHT, 100, False)
    assert _step(FLIGHT, 100, wants=False, landed=False) == (FLIGHT, 100, False)


def test_arming_in_the_air_flies_at_once_with_fresh_controllers():
    assert _step(DISARMED, -1, landed=False) == (FLIGHT, 100, True)


def test_touchdown_in_a_landing_mode_idles_unless_the_setpoint_climbs_again():
    assert _step(FLIGHT, 100, touched_down=True) == (GROUND, 100, False)
    assert _step(FLIGHT, 100, touched_down=True, wants=True) == (FLIGHT, 100, False)
    # Landed, but not in a mode that lands (e.g. resting on the ground in Hold): keeps flying.
    assert _step(FLIGHT, 100, landed=True, touched_down=False) == (FLIGHT, 100, False)


def test_a_new_arming_between_two_ticks_is_a_new_start():
    """Disarm and re-arm between two position ticks: the state belongs to the old arming."""
    assert _step(FLIGHT, 100, now=250, landed=False) == (FLIGHT, 250, True)
    assert _step(FLIGHT, 100, now=250, landed=True) == (GROUND, 250, True)


def test_wants_to_fly_reads_climb_from_position_velocity_or_thrust():
    hover = 0.5
    assert wants_to_fly(True, -1.0, NAN, 0.0, None, hover)  # a height setpoint 1 m up
    assert not wants_to_fly(True, -0.1, NAN, 0.0, None, hover)  # within the margin
    assert wants_to_fly(True, NAN, -0.5, 0.0, None, hover)  # climbing at 0.5 m/s
    assert not wants_to_fly(True, NAN, -0.2, 0.0, None, hover)
    assert not wants_to_fly(True, NAN, NAN, 0.0, None, hover)
    assert wants_to_fly(False, NAN, NAN, 0.0, 0.3, hover)  # attitude modes: above half the hover thrust
    assert not wants_to_fly(False, NAN, NAN, 0.0, 0.2, hover)
    assert not wants_to_fly(False, NAN, NAN, 0.0, None, hover)
    assert takeoff.NAMES[FLIGHT] == "flight"
