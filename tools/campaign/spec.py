"""The campaign file format (TOML) and its deterministic expansion into runs.

    name = "hover-wind"                 # default: the file's name
    scenario = "hover-short.toml"       # built-in scenario name, or a path (relative to this file, then cwd)
    runs = 200                          # total runs (or `samples` = random draws per grid point)
    seed = 1                            # seeds the random distributions (not the flights: vary `seed` for that)
    mode = "pil"                        # pil (the processes, default) | mil (in-process); `--mil` overrides
    timeout_s = 120                     # wall seconds per run attempt (default 120 + the scenario's duration)
    retries = 1                         # attempts after a run errors (crash, killed, timeout)
    steps = "all"                       # per-step data file <run_id>.npz: all | failed | none
    worst = 10                          # how many worst runs the report lists (with repro commands)
    worst_by = "x_rmse"                 # rank them by this metric (default the first); "-name" = lowest first
    firmware_airframe = "nominal"       # nominal: airframe.* overrides change the plant only | same: both

    [overrides]                         # fixed changes to the base scenario (same paths as [vary])
    duration_s = 8.0

    [vary]                              # what changes from run to run
    seed = { sequence = 0 }             # per sample: 0, 1, 2, ...
    wind.speed_m_s = { uniform = [0.0, 4.0] }
    wind.from_deg = { uniform = [0.0, 360.0] }
    params.MPC_XY_P = [0.8, 0.95, 1.1]  # a list is a grid axis

    [[assert]]                          # extra assertions, scenario format; the scenario's own still apply
    signal = "x"
    ref = 0.0
    after_s = 5.0
    max_abs_error = 0.5

    [[metric]]                          # collected per run; distributions in the report
    name = "x_rmse"
    signal = "x"                        # any signal of tools/scenario/assertions.py
    kind = "rmse"                       # see METRIC_KINDS
    ref = 0.0                           # a number or a signal; default the scenario's reference
    after_s = 5.0                       # window (before_s too); step_t / settle_band_pct for settle_s, overshoot_pct

Paths (in [vary] and [overrides]) name what changes:
  any scenario key: seed, duration_s, noise, gust_std_m_s, controller, preset, home, wind_ned_m_s,
      with an index for one component (wind_ned_m_s.0); params.NAME; events.N.FIELD (N in file order)
  wind.speed_m_s, wind.from_deg   the horizontal wind as speed and the direction it blows from
                                  (0 = from the north), replacing wind_ned_m_s's north and east parts
  airframe                        a stock airframe name or an airframe file
  airframe.SECTION.KEY            one value of the airframe file (airframe.body.mass_kg,
                                  airframe.sensors.gyro.noise_std, airframe.rotors.0.x_m)
  noise_scale                     multiplies every sensor noise_std* of the airframe
  (initial state: the scenario format has no initial-state keys yet; see README.md)

Distributions:
  grid axes (their product is the grid):  [v1, v2, ...] or { values = [...] },
      { range = [start, stop] } / { range = [start, stop, step] } (stop excluded), { linspace = [a, b, n] };
      `zip = "NAME"` on several grid axes walks them together (equal lengths) instead of crossing them.
  random axes (one draw per sample):  { uniform = [lo, hi] }, { normal = [mean, std] } (min/max clip),
      { loguniform = [lo, hi] }, { randint = [lo, hi] } (hi excluded), { choice = [...] } (weights),
      { sequence = START } (START + the sample number); lo/hi (and mean/std) may be vectors.
  a plain value: a fixed override.

Expansion: runs = grid points x samples, index = grid_point * samples + sample. A random axis's
draw depends only on (campaign seed, its path, the sample number): every grid point sees the
same samples (common random numbers), and adding an axis leaves the others' draws unchanged.
A run id is `<index>-<digest>`, the digest covering everything that decides the run's result
(resolved scenario, airframe, mode, metrics): the same file gives the same ids, so --resume
skips exactly the finished runs, and a changed run gets a new id.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import tomllib
import zlib
from dataclasses import dataclass, field

import numpy as np

from ..scenario import format as scenario_format

GRID_KINDS = {"values", "range", "linspace"}
RANDOM_KINDS = {"uniform", "normal", "loguniform", "randint", "choice", "sequence"}
SPEC_OPTIONS = {"zip", "min", "max", "weights"}
METRIC_KINDS = {  # kind -> the assertion check that yields it (evaluated with an infinite limit)
    "rmse": ("rmse_max", math.inf), "max_abs_error": ("max_abs_error", math.inf),
    "final_abs_error": ("final_abs_error", math.inf), "max_deviation": ("max_deviation", math.inf),
    "min": ("min", -math.inf), "max": ("max", math.inf), "overshoot_pct": ("overshoot_pct_max", math.inf),
    "settle_s": ("settle_s_max", math.inf),
    "mean": None, "std": None, "mean_abs_error": None,
}
CAMPAIGN_KEYS = {"name", "description", "scenario", "runs", "samples", "seed", "mode", "timeout_s", "retries",
                 "steps", "worst", "worst_by", "firmware_airframe", "overrides", "vary", "assert", "metric"}
METRIC_KEYS = {"name", "signal", "kind", "ref", "after_s", "before_s", "step_t", "settle_band_pct"}
SCENARIO_KEYS = {"name", "description", "airframe", "controller", "preset", "duration_s", "seed", "home", "noise",
                 "wind_ned_m_s", "gust_std_m_s", "params", "events", "assert", "tolerances"}
SPECIAL_PATHS = {"wind.speed_m_s", "wind.from_deg", "noise_scale", "airframe"}


class CampaignError(ValueError):
    pass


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


@dataclass
class RunSpec:
    run_id: str
    index: int
    grid_point: int
    sample: int
    varied: dict  # path -> value, what this run changes (varied axes only)
    spec: dict    # the self-contained description the run process needs (JSON-able)


@dataclass
class Campaign:
    name: str
    path: str
    description: str
    scenario_ref: str
    scenario_path: str
    base: dict  # the base scenario's raw TOML document
    overrides: dict
    axes: list
    samples: int
    seed: int
    mode: str
    timeout_s: float
    retries: int
    steps: str
    worst: int
    worst_by: str
    firmware_airframe: str
    extra_asserts: list
    metrics: list
    grid: list = field(default_factory=list)  # list of {path: value}, one per grid point
    _expanded: dict = field(default_factory=dict, repr=False)  # mode -> runs (expansion is pure)

    @property
    def n_runs(self) -> int:
        return len(self.grid) * self.samples

    def with_mode(self, mode: str) -> "Campaign":
        c = copy.copy(self)
        c.mode = mode
        return c

    def expand(self) -> list[RunSpec]:
        """Every run, in index order. Deterministic: a function of the file (and the base files) only."""
        if self.mode not in self._expanded:
            self._expanded[self.mode] = self._expand()
        return self._expanded[self.mode]

    def _expand(self) -> list[RunSpec]:
        random_axes = [a for a in self.axes if not a.is_grid]
        draws = [{a.path: _draw(a, self.seed, s) for a in random_axes} for s in range(self.samples)]
        out = []
        for g, point in enumerate(self.grid):
            for s in range(self.samples):
                index = g * self.samples + s
                varied = {**point, **draws[s]}
                spec = build_run(self, {**self.overrides, **varied})
                digest = hashlib.sha256(_canonical({k: spec[k] for k in ("scenario", "airframe", "mode", "metrics",
                                                                          "firmware_params")}).encode())
                run_id = f"{index:05d}-{digest.hexdigest()[:8]}"
                spec.update(run_id=run_id, index=index, varied=varied, campaign=self.name)
                out.append(RunSpec(run_id, index, g, s, varied, spec))
        return out


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


# -- loading ---------------------------------------------------------------------------------------
def load(path: str) -> Campaign:
    try:
        with open(path, "rb") as f:
            raw = tomllib.load(f)
    except OSError as e:
        raise CampaignError(f"cannot read campaign {path}: {e.strerror or e}") from None
    except tomllib.TOMLDecodeError as e:
        raise CampaignError(f"campaign {path}: not valid TOML: {e}") from None
    return parse(raw, path)


def parse(raw: dict, path: str = "<campaign>") -> Campaign:
    def fail(msg):
        raise CampaignError(f"{path}: {msg}")

    unknown = set(raw) - CAMPAIGN_KEYS
    if unknown:
        fail(f"unknown keys {sorted(unknown)} (known: {sorted(CAMPAIGN_KEYS)})")
    if "scenario" not in raw:
        fail("needs `scenario` (a built-in scenario name or a scenario file)")
    here = os.path.dirname(os.path.abspath(path)) if not path.startswith("<") else os.getcwd()
    scenario_path = _resolve_scenario(str(raw["scenario"]), here, fail)
    try:
        with open(scenario_path, "rb") as f:
            base = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        fail(f"cannot read scenario {scenario_path}: {e}")
    base = _embed_airframe(base, os.path.dirname(scenario_path), fail)

    mode = str(raw.get("mode", "pil"))
    if mode not in ("pil", "mil"):
        fail(f"mode {mode!r}: pil or mil")
    steps = str(raw.get("steps", "all"))
    if steps not in ("all", "failed", "none"):
        fail(f"steps {steps!r}: all, failed or none")
    fw_af = str(raw.get("firmware_airframe", "nominal"))
    if fw_af not in ("nominal", "same"):
        fail(f"firmware_airframe {fw_af!r}: nominal or same")

    overrides = {}
    for p, v in _flatten(raw.get("overrides", {})):
        if isinstance(v, dict):
            fail(f"overrides: {p} = {v!r}: a fixed value, not a distribution")
        overrides[p] = v
    axes = [_axis(p, v, fail) for p, v in _flatten(raw.get("vary", {}))]
    axes = [a for a in axes if a is not None]
    for a in axes:
        if a.path in overrides:
            fail(f"{a.path} is both in [overrides] and [vary]")
    for p in list(overrides) + [a.path for a in axes]:
        _check_path(p, base, fail)

    grid = _grid([a for a in axes if a.is_grid], fail)
    has_random = any(not a.is_grid for a in axes)
    if "runs" in raw and "samples" in raw:
        fail("give runs or samples, not both")
    if "samples" in raw:
        samples = int(raw["samples"])
    elif "runs" in raw:
        runs = int(raw["runs"])
        if runs <= 0 or runs % len(grid):
            fail(f"runs = {runs} is not a positive multiple of the {len(grid)} grid points")
        samples = runs // len(grid)
    else:
        if has_random:
            fail("random distributions need `runs` (or `samples`): how many draws")
        samples = 1
    if samples <= 0:
        fail("samples must be positive")
    if samples > 1 and not has_random:
        fail(f"{samples} samples per grid point but nothing random varies: the repeats would be identical")

    metrics = [_metric(i, m, fail) for i, m in enumerate(raw.get("metric", []))]
    names = [m["name"] for m in metrics]
    if len(set(names)) != len(names):
        fail(f"metric names repeat: {names}")
    worst_by = str(raw.get("worst_by", names[0] if names else ""))
    if worst_by and worst_by.lstrip("-") not in names:
        fail(f"worst_by {worst_by!r}: not a metric ({names})")
    extra = list(raw.get("assert", []))

    duration = float(overrides.get("duration_s", base.get("duration_s", 20.0)))
    c = Campaign(name=str(raw.get("name") or os.path.splitext(os.path.basename(path))[0]), path=path,
                 description=str(raw.get("description", "")), scenario_ref=str(raw["scenario"]),
                 scenario_path=scenario_path, base=base, overrides=overrides, axes=axes, samples=samples,
                 seed=int(raw.get("seed", 0)), mode=mode,
                 timeout_s=float(raw.get("timeout_s", 120.0 + duration)), retries=int(raw.get("retries", 1)),
                 steps=steps, worst=int(raw.get("worst", 10)), worst_by=worst_by, firmware_airframe=fw_af,
                 extra_asserts=extra, metrics=metrics, grid=grid)
    # Validate every run now (bad values, out-of-range events) rather than one by one in the workers.
    try:
        c.expand()
    except (scenario_format.ScenarioError, ValueError, TypeError, KeyError, IndexError) as e:
        fail(f"a run does not build: {e}")
    return c


def _resolve_scenario(ref: str, here: str, fail) -> str:
    for cand in (os.path.join(here, ref), ref, os.path.join(scenario_format.BUILTIN_DIR, ref + ".toml")):
        if os.path.isfile(cand):
            return os.path.abspath(cand)
    fail(f"no scenario {ref!r} (a file next to the campaign, a path, or a built-in: "
         f"{', '.join(scenario_format.list_builtin())})")


def _embed_airframe(base: dict, scenario_dir: str, fail) -> dict:
    """A scenario whose airframe is a file: keep the file's content (runs are self-contained)."""
    af = str(base.get("airframe", "luukkonen"))
    base = copy.deepcopy(base)
    if af in _stock_airframes():
        return base
    for cand in (af, os.path.join(scenario_dir, af)):
        if os.path.isfile(cand):
            with open(cand, "rb") as f:
                base["airframe"] = {"file": os.path.abspath(cand), "toml": tomllib.load(f)}
            return base
    fail(f"scenario airframe {af!r}: neither a stock airframe nor a file")


def _stock_airframes() -> list:
    from fcuemu.sim.airframe import list_airframes

    return list_airframes()


def _flatten(d: dict, prefix: str = ""):
    """Nested tables -> dotted paths, stopping at a distribution table (a dict with a known kind)."""
    for k, v in d.items():
        p = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict) and not (set(v) & (GRID_KINDS | RANDOM_KINDS)):
            yield from _flatten(v, p)
        else:
            yield p, v


def _axis(path: str, v, fail) -> Axis | None:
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


def _draw(a: Axis, campaign_seed: int, sample: int):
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


def _grid(axes: list, fail) -> list:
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


def _metric(i: int, m: dict, fail) -> dict:
    bad = set(m) - METRIC_KEYS
    if bad or "signal" not in m or "kind" not in m:
        fail(f"metric {i}: needs signal and kind; unknown keys {sorted(bad)}")
    if m["kind"] not in METRIC_KINDS:
        fail(f"metric {i}: kind {m['kind']!r}: one of {sorted(METRIC_KINDS)}")
    if m["kind"] in ("overshoot_pct", "settle_s") and "step_t" not in m:
        fail(f"metric {i}: {m['kind']} needs step_t")
    out = {"name": str(m.get("name") or f"{m['signal']}.{m['kind']}"), "signal": str(m["signal"]),
           "kind": m["kind"], "ref": m.get("ref"), "after_s": float(m.get("after_s", 0.0)),
           "before_s": float(m.get("before_s", math.inf)),
           "step_t": float(m["step_t"]) if "step_t" in m else None,
           "settle_band_pct": float(m.get("settle_band_pct", 2.0))}
    return out


# -- paths -------------------------------------------------------------------------------------------
def _check_path(p: str, base: dict, fail) -> None:
    if p in SPECIAL_PATHS:
        return
    head, _, rest = p.partition(".")
    if head == "airframe":
        af = _airframe_doc(base, base.get("airframe", "luukkonen"))
        try:
            _locate(af, rest.split("."), create=False)
        except (KeyError, IndexError, TypeError):
            fail(f"{p}: the airframe has no {rest!r}")
        return
    if head not in SCENARIO_KEYS or head in ("name", "description", "assert", "tolerances"):
        fail(f"{p}: not a path campaigns vary (scenario keys {sorted(SCENARIO_KEYS - {'name', 'description'})}, "
             f"params.NAME, events.N.FIELD, {sorted(SPECIAL_PATHS)}, airframe.SECTION.KEY)")
    if head == "params":
        if not rest:
            fail(f"{p}: name the parameter, params.NAME")
        return
    if head == "events":
        parts = rest.split(".")
        if len(parts) < 2 or not parts[0].isdigit() or int(parts[0]) >= len(base.get("events", [])):
            fail(f"{p}: events.N.FIELD with N < {len(base.get('events', []))} (the scenario's events in file order)")


def _locate(doc, parts: list, create: bool):
    """The container and key of a dotted path inside a TOML document (list indices as numbers)."""
    node = doc
    for part in parts[:-1]:
        node = node[int(part)] if isinstance(node, list) else node[part]
    last = parts[-1]
    if isinstance(node, list):
        idx = int(last)
        node[idx]  # IndexError when missing
        return node, idx
    if not create and last not in node:
        raise KeyError(last)
    return node, last


def _airframe_doc(base: dict, af) -> dict:
    """The raw TOML document of an airframe: a stock name or an embedded file."""
    if isinstance(af, dict):
        return copy.deepcopy(af["toml"])
    from fcuemu.sim.airframe import AIRFRAME_DIR

    path = af if os.path.isfile(str(af)) else os.path.join(AIRFRAME_DIR, f"{af}.toml")
    with open(path, "rb") as f:
        return tomllib.load(f)


def _set_value(node, key, value) -> None:
    """Airframe values are { value = ..., source = ... } tables: set the value, say where it came from."""
    cur = node[key]
    if isinstance(cur, dict) and "value" in cur:
        node[key] = {**cur, "value": value, "source": f"campaign override (was {cur['value']!r}: {cur.get('source', '')})"}
    else:
        node[key] = value


def build_run(c: Campaign, assignments: dict) -> dict:
    """The self-contained run description: resolved scenario raw document, airframe document, metrics."""
    sc = copy.deepcopy(c.base)
    sc.setdefault("wind_ned_m_s", [0.0, 0.0, 0.0])
    sc.setdefault("home", list(scenario_format.Scenario.home))
    af_choice = sc.get("airframe", "luukkonen")
    if "airframe" in assignments:
        af_choice = _airframe_value(c, assignments["airframe"])
    af_base_name = _airframe_name(af_choice)
    af_edits = {p[len("airframe."):]: v for p, v in assignments.items() if p.startswith("airframe.")}
    noise_scale = assignments.get("noise_scale")
    for p, v in assignments.items():
        if p in SPECIAL_PATHS or p.startswith("airframe."):
            continue
        parts = p.split(".")
        node, key = _locate(sc, parts, create=True) if parts[0] != "params" else (sc.setdefault("params", {}),
                                                                                   ".".join(parts[1:]))
        node[key] = copy.deepcopy(v)
    if "wind.speed_m_s" in assignments or "wind.from_deg" in assignments:
        wind = [float(x) for x in sc["wind_ned_m_s"]]
        speed0 = math.hypot(wind[0], wind[1])
        from0 = math.degrees(math.atan2(-wind[1], -wind[0])) if speed0 > 0 else 0.0
        speed = float(assignments.get("wind.speed_m_s", speed0))
        frm = math.radians(float(assignments.get("wind.from_deg", from0)))
        sc["wind_ned_m_s"] = [-speed * math.cos(frm), -speed * math.sin(frm), wind[2]]
    sc["assert"] = list(sc.get("assert", [])) + copy.deepcopy(c.extra_asserts)

    airframe = None  # None: a stock airframe by name (sc["airframe"])
    firmware_params = {}
    if isinstance(af_choice, dict) or af_edits or noise_scale is not None:
        doc = _airframe_doc(c.base, af_choice)
        for sub, v in af_edits.items():
            node, key = _locate(doc, sub.split("."), create=False)
            _set_value(node, key, v)
        if noise_scale is not None:
            for sensor in doc.get("sensors", {}).values():
                for k in list(sensor):
                    if k.startswith("noise_std"):
                        cur = sensor[k]["value"] if isinstance(sensor[k], dict) else sensor[k]
                        _set_value(sensor, k, float(cur) * float(noise_scale))
        from fcuemu.sim.airframe import parse_airframe

        parse_airframe(doc, f"{af_base_name} (as the campaign changes it)")  # the sim would refuse it: say so now
        airframe = {"name": af_base_name, "toml": doc}
        if (af_edits or noise_scale is not None) and c.firmware_airframe == "nominal":
            firmware_params = _nominal_firmware_params(c.base, af_choice, doc)
        sc["airframe"] = af_base_name
    else:
        sc["airframe"] = str(af_choice)
    # Nominal firmware configuration: parameters the user set explicitly still win.
    firmware_params = {k: v for k, v in firmware_params.items() if k not in sc.get("params", {})}
    scenario_format.parse({**sc, "airframe": sc["airframe"]}, c.scenario_path)  # validates
    return {"scenario": sc, "airframe": airframe, "firmware_params": firmware_params, "mode": c.mode,
            "metrics": copy.deepcopy(c.metrics), "steps": c.steps, "timeout_s": c.timeout_s,
            "scenario_path": c.scenario_path}


def _airframe_value(c: Campaign, v):
    """A varied airframe: a stock name stays a name; a file is embedded (runs are self-contained)."""
    if isinstance(v, dict) or str(v) in _stock_airframes():
        return v
    for cand in (os.path.join(os.path.dirname(os.path.abspath(c.path)), str(v)), str(v)):
        if os.path.isfile(cand):
            with open(cand, "rb") as f:
                return {"file": os.path.abspath(cand), "toml": tomllib.load(f)}
    raise ValueError(f"airframe {v!r}: neither a stock airframe nor a file")


def _airframe_name(af) -> str:
    if isinstance(af, dict):
        return os.path.splitext(os.path.basename(af["file"]))[0]
    return os.path.splitext(os.path.basename(str(af)))[0]


def _nominal_firmware_params(base: dict, af_choice, perturbed_doc: dict) -> dict:
    """The firmware's airframe-derived parameters from the unperturbed airframe, where they differ.

    The launcher derives the firmware's model (inertia, rotor geometry, hover thrust) from
    the plant's airframe file; a robustness campaign perturbs the plant, not what the firmware
    was configured for, so those parameters are pinned to the nominal airframe's values."""
    from fcuemu.sim.airframe import parse_airframe

    from ..airframes import fcu_defaults

    nominal = fcu_defaults(parse_airframe(_airframe_doc(base, af_choice)))
    perturbed = fcu_defaults(parse_airframe(perturbed_doc))
    return {k: v for k, v in nominal.items() if perturbed.get(k) != v}
