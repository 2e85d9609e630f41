"""PX4's takeoff handling for a multicopter (mc_pos_control's TakeoffHandling, simplified). Pure.

An armed vehicle on the ground idles its motors until its setpoint asks it to leave the
ground; once flying it keeps flying until it has touched down in a mode that lands
(Land, Return, a mission's landing) and the setpoint no longer asks to climb. Every new
arming (a change of `armed_since_us`) starts on the ground with the controllers reset.

    DISARMED --armed--> GROUND --wants to fly--> FLIGHT --touched down, not climbing--> GROUND

`step` is one position-control tick: the new state and whether the controllers' integrators
are to be reset (each tick spent idling on the ground, and at every arming and disarming).
"""

from __future__ import annotations

DISARMED, GROUND, FLIGHT = 0, 1, 2
NAMES = {DISARMED: "disarmed", GROUND: "ground", FLIGHT: "flight"}

CLIMB_MARGIN_M = 0.2        # a position setpoint this far above the vehicle asks to climb
CLIMB_SPEED_M_S = 0.3       # an upward velocity setpoint faster than this asks to climb
HOVER_THRUST_FRACTION = 0.5  # an attitude setpoint with more than this share of hover thrust asks to fly


def wants_to_fly(position_controlled: bool, z_sp_m: float, vz_sp_m_s: float, z_m: float,
                 thrust_sp: float | None, hover_thrust: float) -> bool:
    """Whether the setpoint asks to leave the ground (NaN components are "not set").

    Position-controlled modes: a height setpoint above the vehicle or a climb rate; the
    attitude-controlled ones: collective thrust above half the hover thrust (None: no setpoint).
    """
    if not position_controlled:
        return thrust_sp is not None and thrust_sp > hover_thrust * HOVER_THRUST_FRACTION
    return (z_sp_m == z_sp_m and z_sp_m < z_m - CLIMB_MARGIN_M) or (vz_sp_m_s == vz_sp_m_s and vz_sp_m_s < -CLIMB_SPEED_M_S)


def step(state: int, armed_since_us: int, *, armed: bool, now_armed_since_us: int, landed: bool,
         touched_down: bool, wants: bool) -> tuple[int, int, bool]:
    """(state, armed_since_us, reset controllers) after one tick.

    `touched_down`: landed in a mode that lands (its idle-on-touchdown behaviour) after the
    land detector saw the landing; `wants`: `wants_to_fly(...)` of this tick's setpoint.
    """
    if not armed:
        return DISARMED, -1, state != DISARMED
    rearmed = now_armed_since_us != armed_since_us
    if rearmed or state != FLIGHT:
        if landed and not wants:
            return GROUND, now_armed_since_us, True
        return FLIGHT, now_armed_since_us, rearmed
    if touched_down and not wants:
        return GROUND, now_armed_since_us, False
    return FLIGHT, now_armed_since_us, False
