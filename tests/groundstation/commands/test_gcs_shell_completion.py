"""Tab completion in `gcs shell` (the pure part: candidates for the word being typed)."""

from fcuemu.groundstation.commands.shell import completions


def test_gcs_complete_commands_and_subcommands():
    assert completions([], "mo") == ["mode"]
    assert set(completions([], "")) >= {"status", "arm", "mission", "param", "quit"}
    assert completions(["mission"], "d") == ["download"]
    assert completions(["param"], "s") == ["set", "save"]


def test_gcs_complete_modes_conditions_and_params():
    assert completions(["mode"], "AUTO.L") == ["AUTO.LOITER", "AUTO.LAND"]
    assert completions(["mode"], "auto.m") == ["AUTO.MISSION"]
    assert "landed" in completions(["wait"], "la") and "landed_state=" in completions(["wait"], "la")
    assert completions(["wait"], "mode=AUTO.R") == ["mode=AUTO.RTL"]
    assert completions(["wait"], "al") == ["alt", "alt_amsl"]
    names = ["MPC_XY_P", "MPC_Z_P", "MIS_TAKEOFF_ALT"]
    assert completions(["param", "get"], "mpc", names) == ["MPC_XY_P", "MPC_Z_P"]
    assert completions(["param", "set"], "MIS", names) == ["MIS_TAKEOFF_ALT"]
    assert completions(["param", "set", "MIS_TAKEOFF_ALT"], "", names) == []  # the value is free


def test_gcs_complete_files(tmp_path):
    (tmp_path / "a.plan").write_text("{}")
    (tmp_path / "sub").mkdir()
    got = completions(["mission", "upload"], str(tmp_path) + "/")
    assert got == [str(tmp_path / "a.plan"), str(tmp_path / "sub") + "/"]
    assert completions(["takeoff"], "") == []
