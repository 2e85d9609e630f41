"""Strict checks of TOML / JSON documents against a small declarative schema.

A schema is built from `Num`, `Str`, `Bool`, `Vec`, `List`, `Table`, `Tagged` and `Any`;
`check(doc, schema, file)` returns the document (numbers as given) or raises `SchemaError`
whose one-line message names the file, the key path and what is allowed:

    hover.toml: events[2].alt_mm: unknown key (allowed: action, alt_m, t; did you mean 'alt_m'?)
    hover.toml: duration_s: must be a number > 0 (got 'abc')
    hover.toml: home: must be a list of 3 numbers (got 5)

Key paths are dotted, list items are [i] (counted from 0, in file order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .argtypes import InputError, in_range, suggest


class SchemaError(InputError):
    """A document that does not fit its schema; the message is one line naming file and key."""


def _show(v) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class Node:
    def check(self, v, where: str, fail):  # pragma: no cover - the base
        raise NotImplementedError

    describe = "a value"


@dataclass
class Any(Node):
    describe = "anything"

    def check(self, v, where, fail):
        return v


@dataclass
class Num(Node):
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False

    @property
    def describe(self) -> str:
        kind = "an integer" if self.integer else "a number"
        rng = in_range(math.nan, self.lo, self.hi, self.lo_open, self.hi_open).replace(" (a finite number)", "")
        return kind if rng == "finite" else f"{kind} {rng}"

    def check(self, v, where, fail):
        if not _is_num(v) or (self.integer and not isinstance(v, int)):
            fail(where, f"must be {self.describe} (got {_show(v)})")
        bad = in_range(float(v), self.lo, self.hi, self.lo_open, self.hi_open)
        if bad:
            fail(where, f"must be {'an integer' if self.integer else 'a number'} {bad} (got {_show(v)})")
        return v


@dataclass
class Str(Node):
    choices: tuple | None = None
    nonempty: bool = False

    @property
    def describe(self) -> str:
        return f"one of {', '.join(map(repr, self.choices))}" if self.choices else "a string"

    def check(self, v, where, fail):
        if not isinstance(v, str):
            fail(where, f"must be {self.describe} (got {_show(v)})")
        if self.choices is not None and v not in self.choices:
            name = where.rsplit(".", 1)[-1].split("[", 1)[0] or "value"
            fail(where, f"unknown {name} {v!r}{suggest(v, self.choices)} ({self.describe})")
        if self.nonempty and not v.strip():
            fail(where, "must not be empty")
        return v


@dataclass
class Bool(Node):
    describe = "true or false"

    def check(self, v, where, fail):
        if not isinstance(v, bool):
            fail(where, f"must be true or false (got {_show(v)})")
        return v


@dataclass
class Vec(Node):
    n: int
    item: Num = field(default_factory=Num)

    @property
    def describe(self) -> str:
        return f"a list of {self.n} numbers"

    def check(self, v, where, fail):
        if not (isinstance(v, (list, tuple)) and len(v) == self.n and all(_is_num(x) for x in v)):
            fail(where, f"must be {self.describe} (got {_show(v)})")
        for i, x in enumerate(v):
            self.item.check(x, f"{where}[{i}]", fail)
        return v


@dataclass
class List(Node):
    item: Node
    min_len: int = 0

    describe = "a list"

    def check(self, v, where, fail):
        if not isinstance(v, list):
            fail(where, f"must be a list (got {_show(v)})")
        if len(v) < self.min_len:
            fail(where, f"needs at least {self.min_len} item{'s' if self.min_len > 1 else ''}")
        return [self.item.check(x, f"{where}[{i}]", fail) for i, x in enumerate(v)]


@dataclass
class Table(Node):
    """Known keys with their schema; `required` must be there; `extra` (a schema) admits any other key."""

    fields: dict
    required: tuple = ()
    extra: Node | None = None

    describe = "a table"

    def check(self, v, where, fail):
        if not isinstance(v, dict):
            fail(where, f"must be a table (got {_show(v)})")
        prefix = f"{where}." if where else ""
        for k in v:
            if k not in self.fields and self.extra is None:
                allowed = sorted(self.fields)
                fail(f"{prefix}{k}", f"unknown key (allowed: {', '.join(allowed) or 'none'}{_mean(k, allowed)})")
        for k in self.required:
            if k not in v:
                fail(f"{prefix}{k}", f"missing (required: {', '.join(self.required)})")
        return {k: (self.fields.get(k) or self.extra).check(x, f"{prefix}{k}", fail) for k, x in v.items()}


def _mean(word: str, options) -> str:
    s = suggest(word, options)
    return f"; {s.strip()[1:-1]}" if s else ""


@dataclass
class Tagged(Node):
    """A table whose key `tag` chooses its schema (an event's `action`); `common` fields apply to all."""

    tag: str
    variants: dict
    common: dict = field(default_factory=dict)
    common_required: tuple = ()

    describe = "a table"

    def check(self, v, where, fail):
        if not isinstance(v, dict):
            fail(where, f"must be a table (got {_show(v)})")
        if self.tag not in v:
            fail(f"{where}.{self.tag}", f"missing (one of {', '.join(sorted(self.variants))})")
        kind = v[self.tag]
        if kind not in self.variants:
            fail(f"{where}.{self.tag}", f"unknown {self.tag} {_show(kind)}{suggest(kind, self.variants)} "
                                        f"(one of {', '.join(sorted(self.variants))})")
        variant: Table = self.variants[kind]
        table = Table({**self.common, self.tag: Str(), **variant.fields},
                      self.common_required + variant.required)
        return table.check(v, where, fail)


def check(doc, schema: Node, file: str):
    """`doc` checked against `schema`; SchemaError('FILE: KEY: message') at the first problem."""

    def fail(where: str, message: str):
        raise SchemaError(f"{file}: {where}: {message}" if where else f"{file}: {message}")

    return schema.check(doc, "", fail)
