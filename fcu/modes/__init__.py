"""Flight modes, one file each (PX4's modes and custom_mode numbers)."""

from .hold import Hold
from .land import Land
from .mission import Mission
from .offboard import Offboard
from .posctl import Altctl, Posctl
from .rtl import Rtl
from .stabilized import Manual, Stabilized
from .takeoff import Takeoff

MODES = {m.name: m for m in (Manual, Stabilized, Altctl, Posctl, Takeoff, Hold, Mission, Rtl, Land, Offboard)}
# PX4 SITL without RC comes up in Hold, where MAVSDK's arm-then-takeoff works.
BOOT_MODE = "AUTO.LOITER"


def mode_by_custom(custom_mode: int):
    """The mode class for a PX4 custom_mode value (main << 16 | sub << 24), or None."""
    main = (custom_mode >> 16) & 0xFF
    sub = (custom_mode >> 24) & 0xFF
    for m in MODES.values():
        if m.main == main and (m.sub == sub or (main != 4 and sub == 0)):
            return m
    if main == 4 and sub == 0:  # AUTO without a sub mode: PX4 treats it as Hold
        return Hold
    return None
