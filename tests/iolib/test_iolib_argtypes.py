"""The shared argparse types and the one-line parser: the range or the close match in the message."""

import pytest

from fcuemu.iolib import argtypes as at


@pytest.mark.parametrize("conv,text,value", [
    (at.positive, "2.5", 2.5), (at.non_negative, "0", 0.0), (at.int_range(1, 255), "0x10", 16),
    (at.auto_or_int(0, 9), "AUTO", "auto"), (at.auto_or_int(0, 9), "3", "3"),
    (at.lat_lon_alt, "47.3,8.5,488", (47.3, 8.5, 488.0)), (at.numbers_list(0), "0,1", (0.0, 1.0)),
    (at.one_of_list(("roll", "pitch"), "axis"), "pitch,roll", ["pitch", "roll"]),
])
def test_good_values(conv, text, value):
    assert conv(text) == value


@pytest.mark.parametrize("conv,text,message", [
    (at.positive, "0", "must be > 0 (got 0)"), (at.positive, "nan", "a finite number"),
    (at.non_negative, "-3", "must be >= 0 (got -3)"), (at.positive, "fast", "'fast' is not a number"),
    (at.int_range(1, 255), "256", "must be in [1, 255] (got 256)"), (at.int_range(1, 255), "1.5", "not an integer"),
    (at.auto_or_int(0, 9), "foo", "'auto' or an integer in [0, 9]"),
    (at.lat_lon_alt, "1,2", "expects 3 comma-separated numbers"), (at.lat_lon_alt, "95,0,0", "LAT must be in [-90, 90]"),
    (at.one_of_list(("roll", "pitch"), "axis"), "rol", "unknown axis 'rol' (did you mean 'roll'?)"),
    (at.name_or_file("airframe", lambda: ["luukkonen", "seed001"]), "luukonen", "did you mean 'luukkonen'?"),
    (at.name_or_file("airframe", lambda: ["luukkonen"]), "missing.toml", "no airframe file 'missing.toml'"),
    (at.existing_file("parameter file"), "/no/such/file", "no parameter file"),
])
def test_bad_values_say_what_is_allowed(conv, text, message):
    with pytest.raises(at.ArgumentTypeError, match=None) as e:
        conv(text)
    assert message in str(e.value)


def test_the_parser_errors_in_one_line_with_a_close_match(capsys):
    p = at.Parser(prog="prog")
    p.add_argument("--speed", type=at.non_negative)
    sub = p.add_subparsers(dest="cmd")
    sub.add_parser("sitl").add_argument("--duration", type=at.positive)
    for argv, needle in ((["--speed", "-1"], "argument --speed: must be >= 0"), (["sitll"], "did you mean 'sitl'"),
                         (["sitl", "--duraton", "1"], "did you mean '--duration'")):
        with pytest.raises(SystemExit) as e:
            p.parse_args(argv)
        err = capsys.readouterr().err
        assert e.value.code == 2 and len(err.strip().splitlines()) == 1 and needle in err, err
