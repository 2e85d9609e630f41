"""What a campaign varies: the axes of [vary], grid and random, and how they are expanded and drawn.

Grid axes (`values`, `range`, `linspace`) expand to lists whose product is the grid (`zip` groups
walk together); random axes (`uniform`, `normal`, `loguniform`, `randint`, `choice`, `sequence`)
draw one value per sample, a function of (campaign seed, the axis's path, the sample number) only.
The format is in spec.py's docstring.
"""

from __future__ import annotations

import copy
import itertools
import math
import zlib
from dataclasses import dataclass, field

import numpy as np

GRID_KINDS = {"values", "range", "linspace"}
RANDOM_KINDS = {"uniform", "normal", "loguniform", "randint", "choice", "sequence"}
SPEC_OPTIONS = {"zip", "min", "max", "weights"}


@dataclass
class Axis:
    path: str
    kind: str  # a GRID_KINDS or RANDOM_KINDS name
    args: object
    options: dict = field(default_factory=dict)
    values: list | None = None  # grid axes: the expanded list

    @property
    def is_grid(self) -> bool:
        return self.kind in GRID_KINDS

    def describe(self) -> str:
        if self.is_grid:
            return f"{len(self.values)} values" + (f" (zip {self.options['zip']})" if "zip" in self.options else "")
        return f"{self.kind} {self.args!r}"


def flatten(d: dict, prefix: str = ""):
    """Nested tables -> dotted paths, stopping at a distribution table (a dict with a known kind)."""
    for k, v in d.items():
        p = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict) and not (set(v) & (GRID_KINDS | RANDOM_KINDS)):
            yield from flatten(v, p)
        else:
            yield p, v


def parse_axis(path: str, v, fail) -> Axis | None:
    if isinstance(v, list):
        v = {"values": v}
    if not isinstance(v, dict):
        fail(f"vary: {path} = {v!r}: a list, or a table such as {{ uniform = [lo, hi] }} (fixed values go in "
             "[overrides])")
    kinds = set(v) & (GRID_KINDS | RANDOM_KINDS)
    bad = set(v) - GRID_KINDS - RANDOM_KINDS - SPEC_OPTIONS
    if len(kinds) != 1 or bad:
        fail(f"vary: {path}: one of {sorted(GRID_KINDS | RANDOM_KINDS)} (options {sorted(SPEC_OPTIONS)}), got "
             f"{sorted(v)}")
    kind = kinds.pop()
    args = v[kind]
    options = {k: v[k] for k in SPEC_OPTIONS if k in v}
    a = Axis(path, kind, args, options)
    if kind == "values":
        if not isinstance(args, list) or not args:
            fail(f"vary: {path}: values needs a non-empty list")
        a.values = list(args)
    elif kind == "range":
        if not isinstance(args, list) or len(args) not in (2, 3):
            fail(f"vary: {path}: range = [start, stop] or [start, stop, step]")
        start, stop = args[0], args[1]
        step = args[2] if len(args) == 3 else 1
        if not step:
            fail(f"vary: {path}: range step 0")
        if all(isinstance(x, int) for x in (start, stop, step)):
            a.values = list(range(start, stop, step))
        else:
            n = max(0, math.ceil((stop - start) / step - 1e-9))
            a.values = [float(start + i * step) for i in range(n)]
        if not a.values:
            fail(f"vary: {path}: range {args} is empty")
    elif kind == "linspace":
        if not isinstance(args, list) or len(args) != 3 or int(args[2]) < 1:
            fail(f"vary: {path}: linspace = [first, last, count]")
        a.values = [float(x) for x in np.linspace(float(args[0]), float(args[1]), int(args[2]))]
    else:
        if "zip" in options:
            fail(f"vary: {path}: zip is for grid axes")
        _check_random(a, fail)
    return a


def _check_random(a: Axis, fail) -> None:
    k, args = a.kind, a.args
    if k == "sequence":
        if not isinstance(args, int):
            fail(f"vary: {a.path}: sequence = START (an integer)")
        return
    if k == "choice":
        if not isinstance(args, list) or not args:
            fail(f"vary: {a.path}: choice needs a non-empty list")
        w = a.options.get("weights")
        if w is not None and (len(w) != len(args) or any(x < 0 for x in w) or sum(w) <= 0):
            fail(f"vary: {a.path}: weights need one non-negative number per choice")
        return
    if not isinstance(args, list) or len(args) != 2:
        fail(f"vary: {a.path}: {k} = [a, b]")
    lo, hi = (np.asarray(x, dtype=float) for x in args)
    if lo.shape != hi.shape:
        fail(f"vary: {a.path}: {k} bounds of different shapes")
    if k in ("uniform", "loguniform", "randint") and np.any(hi < lo):
        fail(f"vary: {a.path}: {k} needs lo <= hi")
    if k == "loguniform" and np.any(lo <= 0):
        fail(f"vary: {a.path}: loguniform needs positive bounds")
    if k == "randint" and not all(isinstance(x, int) for x in args):
        fail(f"vary: {a.path}: randint = [lo, hi] integers (hi excluded)")
    if k == "normal" and np.any(hi < 0):
        fail(f"vary: {a.path}: normal = [mean, std] with std >= 0")


def draw(a: Axis, campaign_seed: int, sample: int):
    """One value of a random axis for one sample: a function of (campaign seed, path, sample) only."""
    if a.kind == "sequence":
        return int(a.args) + sample
    rng = np.random.default_rng([campaign_seed & 0xFFFFFFFF, zlib.crc32(a.path.encode()), sample])
    if a.kind == "choice":
        w = a.options.get("weights")
        p = None if w is None else np.asarray(w, dtype=float) / float(np.sum(w))
        return copy.deepcopy(a.args[int(rng.choice(len(a.args), p=p))])
    lo, hi = (np.asarray(x, dtype=float) for x in a.args)
    if a.kind == "uniform":
        v = rng.uniform(lo, hi)
    elif a.kind == "loguniform":
        v = np.exp(rng.uniform(np.log(lo), np.log(hi)))
    elif a.kind == "normal":
        v = rng.normal(lo, hi)
    else:  # randint
        v = rng.integers(int(a.args[0]), int(a.args[1]))
        return int(v)
    if "min" in a.options or "max" in a.options:
        v = np.clip(v, a.options.get("min", -np.inf), a.options.get("max", np.inf))
    return [float(x) for x in v] if np.ndim(v) else float(v)


def grid_points(axes: list, fail) -> list:
    """The grid points in order (first axis slowest); zip groups walk together as one axis."""
    groups: list = []  # list of lists of axes
    by_zip: dict = {}
    for a in axes:
        z = a.options.get("zip")
        if z is None:
            groups.append([a])
        elif z in by_zip:
            if len(a.values) != len(by_zip[z][0].values):
                fail(f"vary: zip group {z!r}: {a.path} has {len(a.values)} values, "
                     f"{by_zip[z][0].path} has {len(by_zip[z][0].values)}")
            by_zip[z].append(a)
        else:
            by_zip[z] = [a]
            groups.append(by_zip[z])
    columns = [[{a.path: a.values[i] for a in g} for i in range(len(g[0].values))] for g in groups]
    return [dict(kv for part in combo for kv in part.items()) for combo in itertools.product(*columns)] or [{}]
