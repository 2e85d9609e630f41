"""PX4 mode table: custom_mode numbers, names, aliases, DO_SET_MODE parameters."""

import pytest

from fcuemu.groundstation.protocols import modes

# The contract's table (shared/reference/mavsdk-contract.md).
CONTRACT = {
    "MANUAL": 65536, "ALTCTL": 131072, "POSCTL": 196608, "OFFBOARD": 393216, "STABILIZED": 458752,
    "AUTO.TAKEOFF": 33816576, "AUTO.LOITER": 50593792, "AUTO.MISSION": 67371008, "AUTO.RTL": 84148224,
    "AUTO.LAND": 100925440,
}


@pytest.mark.parametrize("name,custom", sorted(CONTRACT.items()))
def test_gcs_mode_custom_mode_numbers(name, custom):
    assert modes.custom_mode(name) == custom
    assert modes.mode_name(custom, 1) == name
    main, sub = modes.PX4_MODES[name]
    assert custom == (main << 16) | (sub << 24)


def test_gcs_mode_set_mode_params_keep_armed_flag():
    assert modes.set_mode_params("AUTO.LOITER", armed=False) == (1.0, 4.0, 3.0)
    assert modes.set_mode_params("AUTO.LOITER", armed=True) == (129.0, 4.0, 3.0)
    assert modes.set_mode_params("posctl", armed=True) == (129.0, 3.0, 0.0)


def test_gcs_mode_aliases_and_case():
    assert modes.normalize("hold") == "AUTO.LOITER"
    assert modes.normalize("Rtl") == "AUTO.RTL"
    assert modes.normalize("auto.mission") == "AUTO.MISSION"
    assert modes.same_mode("HOLD", "AUTO.LOITER")
    with pytest.raises(modes.UnknownMode, match="unknown flight mode"):
        modes.normalize("FLY")


def test_gcs_mode_decoding_edge_cases():
    assert modes.mode_name(modes.custom_mode("AUTO.LOITER"), base_mode=0).startswith("BASE(")  # no custom flag
    assert modes.mode_name((4 << 16) | (7 << 24)) == "UNKNOWN(4/7)"
    assert modes.mode_name((3 << 16) | (1 << 24)) == "POSCTL.ORBIT"
    assert modes.mode_name((2 << 16) | (9 << 24)) == "ALTCTL"  # non-AUTO sub modes are ignored


def test_gcs_mode_completion():
    assert modes.complete("AUTO.L")[:2] == ["AUTO.LOITER", "AUTO.LAND"]
    assert "HOLD" in modes.complete("ho")
    assert modes.complete("zz") == []
