"""Whole-mission checks against home: PX4's mission feasibility checks for a multicopter, plus the ground.

Run on every upload (a failure is the upload's MISSION_ACK error and a STATUSTEXT, the stored
mission unchanged) and again when the mission starts (MISSION_START / the mode switch is refused
with the reason), because home may have moved or been set since. Without a home (no GPS fix yet)
the altitude comparisons of AMSL items wait for the start. The checks:

- a takeoff item at or below home's altitude: "Mission rejected: Takeoff altitude below home
  altitude!" (PX4), and a takeoff after an item with a position: "takeoff not first waypoint item";
- a waypoint or loiter item at or below home's altitude: refused. PX4 flies it; here the ground
  is at home's altitude, so it would fly the vehicle into the ground while reporting progress.
  (Landing items' altitudes are not used: they descend to the ground.)

What PX4 clamps instead of refusing is clamped where the item is flown (fcu/modes/mission.py):
a takeoff below MIS_TAKEOFF_ALT climbs to MIS_TAKEOFF_ALT.
"""

from __future__ import annotations

from . import store as st

ALTITUDE_ITEMS = {st.NAV_WAYPOINT, st.NAV_LOITER_TIME, st.NAV_LOITER_UNLIM, st.NAV_TAKEOFF}
# Items that carry no position (PX4's list of what does not count as the first waypoint).
NO_POSITION = {st.NAV_DELAY, st.DO_JUMP, st.NAV_RETURN_TO_LAUNCH} | st.IMMEDIATE_COMMANDS


def relative_alt_m(item: st.MissionItem, home_alt_amsl: float | None) -> float | None:
    """The item's altitude above home, or None when that needs a home we do not have."""
    if item.frame in st.RELATIVE_FRAMES:
        return item.z
    if home_alt_amsl is None:
        return None
    return item.z - home_alt_amsl


def check(items, home_alt_amsl: float | None) -> None:
    """Raise MissionError (its text says which item and why) for a mission that must not be flown."""
    found_position = False
    for it in items:
        if it.command in ALTITUDE_ITEMS:
            rel = relative_alt_m(it, home_alt_amsl)
            if rel is not None and rel <= 0.0:
                if it.command == st.NAV_TAKEOFF:
                    raise st.MissionError(st.MISSION_INVALID_PARAM7,
                                          f"Mission rejected: Takeoff altitude below home altitude! (item {it.seq}: "
                                          f"{rel:.1f} m above home)")
                raise st.MissionError(st.MISSION_INVALID_PARAM7,
                                      f"Mission rejected: item {it.seq} at {rel:.1f} m above home, into the ground")
        if it.command == st.NAV_TAKEOFF and found_position:
            raise st.MissionError(st.MISSION_ERROR,
                                  f"Mission rejected: takeoff not first waypoint item (item {it.seq})")
        if it.command not in NO_POSITION:
            found_position = True
