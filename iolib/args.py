"""Values typed on a command line the same way by every program: NAME=VALUE parameter assignments."""

from __future__ import annotations


def param_value(text: str) -> int | float:
    """A parameter value as typed: an integer, or a float when it has a point, an exponent, inf or nan.
    ValueError names what is wrong."""
    t = text.strip()
    try:
        if any(c in t for c in ".eEnN"):  # 1.5, 1e3, inf, nan
            return float(t)
        return int(t)
    except ValueError:
        raise ValueError(f"{text!r} is not a number") from None


def format_param_value(value) -> str:
    """A value as `param_value` reads it back with the same type and bits (ints plain, floats by repr)."""
    return str(int(value)) if isinstance(value, (bool, int)) else repr(float(value))


def parse_assignments(items, option: str) -> dict[str, int | float]:
    """['MPC_XY_CRUISE=5', ...] -> {'MPC_XY_CRUISE': 5}; ValueError naming `option` and the bad item."""
    out: dict[str, int | float] = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"{option} expects NAME=VALUE, got {item!r}")
        try:
            out[name.strip()] = param_value(value)
        except ValueError as e:
            raise ValueError(f"{option} {item!r}: {e}") from None
    return out
