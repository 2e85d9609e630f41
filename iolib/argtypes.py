"""Command-line values checked where they are parsed: argparse types and a one-line-error parser.

Every program's options go through these, so a bad value is refused before anything starts,
in one line that names the option and what it accepts:

    fcuemu sitl: argument --speed: must be >= 0 (got -3)
    fcuemu sitl: argument --airframe: unknown airframe 'luukonen' (did you mean 'luukkonen'?; ...)

`Parser` is argparse with that one-line error (and a "did you mean" for unknown sub-commands,
choices and options); `exit_code` is what `error()` exits with (2, as argparse; a program
whose 2 means something else raises instead, see `raise_usage`).
"""

from __future__ import annotations

import argparse
import difflib
import math
import os
import re
import sys

ArgumentTypeError = argparse.ArgumentTypeError


class InputError(ValueError):
    """What a user gave (an option, a file) is wrong: the message is one line naming it and what is
    allowed. Entry points print it and exit 2 (gcs: its own codes), never a traceback."""


def suggest(word: str, options, cutoff: float = 0.6) -> str:
    """' (did you mean 'x'?)' for the closest of `options`, or ''."""
    match = difflib.get_close_matches(str(word), [str(o) for o in options], n=1, cutoff=cutoff)
    return f" (did you mean {match[0]!r}?)" if match else ""


def _n(v) -> str:
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else f"{v:g}"


def _describe_range(lo, hi, lo_open: bool, hi_open: bool) -> str:
    if lo is not None and hi is not None:
        return f"in {'(' if lo_open else '['}{_n(lo)}, {_n(hi)}{')' if hi_open else ']'}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {_n(lo)}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {_n(hi)}"
    return "finite"


def in_range(value: float, lo=None, hi=None, lo_open: bool = False, hi_open: bool = False) -> str | None:
    """None when `value` is finite and inside the range, else what the range is ('>= 0', 'in [1, 255]')."""
    if not math.isfinite(value):
        return _describe_range(lo, hi, lo_open, hi_open) + " (a finite number)"
    if lo is not None and (value < lo or (lo_open and value == lo)):
        return _describe_range(lo, hi, lo_open, hi_open)
    if hi is not None and (value > hi or (hi_open and value == hi)):
        return _describe_range(lo, hi, lo_open, hi_open)
    return None


def number(lo=None, hi=None, *, lo_open: bool = False, hi_open: bool = False, integer: bool = False):
    """An argparse type: a finite float (or an int) in the range; the message says the range."""
    kind = "an integer" if integer else "a number"

    def convert(text: str):
        try:
            value = int(text, 0) if integer else float(text)
        except (TypeError, ValueError):
            raise ArgumentTypeError(f"{text!r} is not {kind}") from None
        bad = in_range(value, lo, hi, lo_open, hi_open)
        if bad:
            raise ArgumentTypeError(f"must be {bad} (got {text})")
        return value

    convert.__name__ = "integer" if integer else "number"
    return convert


positive = number(0, lo_open=True)
non_negative = number(0)
positive_int = number(1, integer=True)
non_negative_int = number(0, integer=True)


def int_range(lo: int | None, hi: int | None):
    return number(lo, hi, integer=True)


def auto_or_int(lo: int, hi: int):
    """'auto', or an integer in [lo, hi] (kept as its text, as the launcher passes it on)."""
    check = int_range(lo, hi)

    def convert(text: str) -> str:
        if text.strip().lower() == "auto":
            return "auto"
        try:
            return str(check(text))
        except ArgumentTypeError as e:
            raise ArgumentTypeError(f"'auto' or an integer in [{lo}, {hi}] ({e})") from None

    convert.__name__ = "instance"
    return convert


def vector(names: tuple, ranges: tuple | None = None):
    """Comma-separated numbers, one per name ('LAT,LON,ALT'), each in its range (lo, hi) or None."""
    ranges = ranges or (None,) * len(names)

    def convert(text: str) -> tuple:
        parts = [p.strip() for p in str(text).split(",")]
        if len(parts) != len(names):
            raise ArgumentTypeError(f"{','.join(names)} expects {len(names)} comma-separated numbers (got {text!r})")
        out = []
        for name, part, rng in zip(names, parts, ranges):
            try:
                v = float(part)
            except ValueError:
                raise ArgumentTypeError(f"{name} {part!r} is not a number (in {text!r})") from None
            lo, hi = rng or (None, None)
            bad = in_range(v, lo, hi)
            if bad:
                raise ArgumentTypeError(f"{name} must be {bad} (got {part})")
            out.append(v)
        return tuple(out)

    convert.__name__ = ",".join(names)
    return convert


lat_lon_alt = vector(("LAT", "LON", "ALT"), ((-90.0, 90.0), (-180.0, 180.0), (-1000.0, 100_000.0)))
ned = vector(("N", "E", "D"))


def name_or_file(kind: str, names, suffix: str = ".toml"):
    """A stock name (`names()` lists them) or the path of an existing file."""

    def convert(text: str) -> str:
        stock = list(names())
        if text in stock or os.path.isfile(text):
            return text
        if text.endswith(suffix) or os.sep in text:
            raise ArgumentTypeError(f"no {kind} file {text!r}")
        raise ArgumentTypeError(f"unknown {kind} {text!r}{suggest(text, stock)}; stock: {', '.join(stock)}; "
                                f"or the path of a {suffix} file")

    convert.__name__ = kind
    return convert


def existing_file(kind: str = "file"):
    def convert(text: str) -> str:
        if not os.path.exists(text):
            raise ArgumentTypeError(f"no {kind} {text!r}")
        if not os.path.isfile(text):
            raise ArgumentTypeError(f"{text!r} is not a file")
        return text

    convert.__name__ = kind
    return convert


def one_of_list(allowed, what: str):
    """Comma-separated items, each one of `allowed` (order kept): 'roll,pitch'."""
    allowed = list(allowed)

    def convert(text: str) -> list:
        items = [x.strip() for x in text.split(",") if x.strip()]
        if not items:
            raise ArgumentTypeError(f"needs one or more {what} of {', '.join(allowed)}")
        for x in items:
            if x not in allowed:
                raise ArgumentTypeError(f"unknown {what} {x!r}{suggest(x, allowed)} (one of {', '.join(allowed)})")
        return items

    convert.__name__ = what
    return convert


def numbers_list(lo=None, hi=None, what: str = "numbers"):
    """Comma-separated numbers, each in the range: '0,1,10'."""
    check = number(lo, hi)

    def convert(text: str) -> tuple:
        items = [x.strip() for x in text.split(",") if x.strip()]
        if not items:
            raise ArgumentTypeError(f"needs one or more comma-separated {what}")
        try:
            return tuple(check(x) for x in items)
        except ArgumentTypeError as e:
            raise ArgumentTypeError(f"{e} in {text!r}") from None

    convert.__name__ = what
    return convert


# -- the parser -----------------------------------------------------------------------------------
_CHOICE = re.compile(r"invalid choice: '([^']*)' \(choose from (.*)\)")
_UNRECOGNIZED = re.compile(r"unrecognized arguments: (.*)")


def _all_options(parser: argparse.ArgumentParser) -> list[str]:
    """Every option string of a parser and of its sub-command parsers."""
    out, todo, seen = [], [parser], set()
    while todo:
        p = todo.pop()
        if id(p) in seen:
            continue
        seen.add(id(p))
        out += [o for o in p._option_string_actions if o.startswith("--")]
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                todo += list(a.choices.values())
    return out


def explain(parser: argparse.ArgumentParser, message: str) -> str:
    """argparse's message, with a 'did you mean' for an unknown choice or option."""
    m = _CHOICE.search(message)
    if m:
        choices = [c.strip().strip("'") for c in m.group(2).split(",")]
        return message + suggest(m.group(1), choices)
    m = _UNRECOGNIZED.search(message)
    if m:
        first = m.group(1).split()[0]
        if first.startswith("--"):
            return message + suggest(first.split("=", 1)[0], _all_options(parser))
    return message


class Parser(argparse.ArgumentParser):
    """argparse whose errors are one line on stderr: 'PROG: MESSAGE', then exit `exit_code`."""

    exit_code = 2

    def error(self, message):
        self.exit(self.exit_code, f"{self.prog}: {explain(self, message)}\n")


def raise_usage(parser: argparse.ArgumentParser, message: str, error: type[Exception]):
    """For a parser's `error()` that raises instead of exiting: `error('PROG: MESSAGE')`."""
    raise error(f"{parser.prog}: {explain(parser, message)}")


def fail(prog: str, message: str, code: int = 2) -> int:
    """Print 'PROG: MESSAGE' as one line on stderr; returns `code` (for `return fail(...)`)."""
    sys.stderr.write(f"{prog}: {' '.join(str(message).split())}\n")
    sys.stderr.flush()
    return code


def quiet_stdout() -> None:
    """stdout's reader went away (a closed pipe): point stdout at /dev/null, so no later write, nor
    the flush at exit, fails again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass
