"""The mode table: PX4's names and custom_mode numbers (from the wire contract), and decoding them."""

from fcuemu.fcu.modes import BOOT_MODE, HOLD, MODES, mode_by_custom
from fcuemu.iolib.wire import PX4_MODES, custom_mode


def test_every_mode_carries_its_px4_numbers():
    for name, cls in MODES.items():
        assert (cls.main, cls.sub) == PX4_MODES[name]
    assert BOOT_MODE == HOLD


def test_custom_modes_decode_as_px4_does():
    for name, cls in MODES.items():
        assert mode_by_custom(custom_mode(cls.main, cls.sub)) is cls
    assert mode_by_custom(custom_mode(4, 0)).name == "AUTO.LOITER"  # AUTO without a sub mode
    assert mode_by_custom(custom_mode(3, 1)).name == "POSCTL.ORBIT"  # a position sub mode
    assert mode_by_custom(custom_mode(3, 0)).name == "POSCTL"
    assert mode_by_custom(custom_mode(3, 2)) is None  # POSCTL.SLOW: not flown here
    assert mode_by_custom(custom_mode(9, 0)) is None


def test_behaviour_is_a_mode_attribute_not_a_name():
    landing = {n for n, c in MODES.items() if c.idles_on_touchdown}
    assert landing == {"AUTO.LAND", "AUTO.RTL", "AUTO.MISSION"}
    assert {n for n, c in MODES.items() if c.disarms_when_landed} == {"AUTO.LAND", "AUTO.RTL"}
    assert {n for n, c in MODES.items() if c.needs_manual} == {"MANUAL", "STABILIZED", "ALTCTL", "POSCTL"}
    assert {n for n, c in MODES.items() if c.then} == {"AUTO.TAKEOFF"}
    assert {n for n, c in MODES.items() if c.orbits} == {"POSCTL.ORBIT"}
