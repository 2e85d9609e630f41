"""Flight modes, one file each (PX4's modes; their custom_mode numbers are in iolib.wire)."""

from fcuemu.iolib.wire import PX4_MAIN_AUTO, split_custom_mode

from .follow_target import FollowTarget
from .hold import Hold
from .land import Land
from .mission import Mission
from .offboard import Offboard
from .orbit import Orbit
from .posctl import Altctl, Posctl
from .rtl import Rtl
from .stabilized import Manual, Stabilized
from .takeoff import Takeoff

MODES = {m.name: m for m in (Manual, Stabilized, Altctl, Posctl, Orbit, Takeoff, Hold, Mission, Rtl, Land, Offboard,
                             FollowTarget)}
HOLD, TAKEOFF, LAND, RTL, MISSION, OFFBOARD = Hold.name, Takeoff.name, Land.name, Rtl.name, Mission.name, Offboard.name
ORBIT = Orbit.name
# PX4 SITL without RC comes up in Hold, where MAVSDK's arm-then-takeoff works.
BOOT_MODE = HOLD


def mode_by_custom(custom_mode: int):
    """The mode class for a PX4 custom_mode value (main << 16 | sub << 24), or None."""
    main, sub = split_custom_mode(custom_mode)
    for m in MODES.values():
        if m.main == main and m.sub == sub:
            return m
    if main == PX4_MAIN_AUTO and sub == 0:  # AUTO without a sub mode: PX4 treats it as Hold
        return Hold
    return None
