"""The campaign file format (TOML), its loading and validation; the reference for every key.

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
      with an index for one component (wind_ned_m_s.0); params.NAME; events.N.FIELD (N in file order);
      assert.N.FIELD (a run's own expectation, e.g. the reaction each failure of a failure matrix gets)
  wind.speed_m_s, wind.from_deg   the horizontal wind as speed and the direction it blows from
                                  (0 = from the north), replacing wind_ned_m_s's north and east parts
  airframe                        a stock airframe name or an airframe file
  airframe.SECTION.KEY            one value of the airframe file (airframe.body.mass_kg,
                                  airframe.sensors.gyro.noise_std, airframe.rotors.0.x_m)
  noise_scale                     multiplies every sensor noise_std* of the airframe
  (initial state: a scenario with `start_from` fans every run out of that snapshot; seed, home,
   noise, controller and preset are then the snapshot's and cannot vary)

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

Modules: this one loads and checks a file; axes.py expands and draws the [vary] axes; runs.py holds
the loaded `Campaign` and builds each run's self-contained description; documents.py edits the
scenario and airframe documents a run is built from.
"""

from __future__ import annotations

import math
import os
import tomllib

from fcuemu.iolib.argtypes import InputError

from ..scenario import format as scenario_format
from .axes import flatten, grid_points, parse_axis
from .documents import airframe_doc, embed_airframe, locate
from .runs import SPECIAL_PATHS, Campaign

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


class CampaignError(InputError):
    pass


def _schema():
    from fcuemu.iolib import schema as s

    from ..scenario.schema import ASSERTION

    metric = s.Table({"name": s.Str(nonempty=True), "signal": s.Str(nonempty=True), "kind": s.Str(tuple(METRIC_KINDS)),
                      "ref": s.Any(), "after_s": s.Num(0), "before_s": s.Num(0), "step_t": s.Num(0),
                      "settle_band_pct": s.Num(0, lo_open=True)}, required=("signal", "kind"))
    return s.Table({
        "name": s.Str(), "description": s.Str(), "scenario": s.Str(nonempty=True),
        "runs": s.Num(1, integer=True), "samples": s.Num(1, integer=True), "seed": s.Num(0, integer=True),
        "mode": s.Str(("pil", "mil")), "timeout_s": s.Num(0, lo_open=True), "retries": s.Num(0, 100, integer=True),
        "steps": s.Str(("all", "failed", "none")), "worst": s.Num(0, integer=True), "worst_by": s.Str(),
        "firmware_airframe": s.Str(("nominal", "same")), "overrides": s.Table({}, extra=s.Any()),
        "vary": s.Table({}, extra=s.Any()), "assert": s.List(ASSERTION), "metric": s.List(metric),
    }, required=("scenario",))


def load(path: str) -> Campaign:
    try:
        with open(path, "rb") as f:
            raw = tomllib.load(f)
    except IsADirectoryError:
        raise CampaignError(f"campaign {path}: a directory, not a TOML file") from None
    except OSError as e:
        raise CampaignError(f"cannot read campaign {path}: {e.strerror or e}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise CampaignError(f"campaign {path}: not valid TOML: {e}") from None
    return parse(raw, path)


def parse(raw: dict, path: str = "<campaign>") -> Campaign:
    def fail(msg):
        raise CampaignError(f"{path}: {msg}")

    from fcuemu.iolib.schema import SchemaError, check

    from ..scenario.schema import check_signal

    unknown = set(raw) - CAMPAIGN_KEYS
    if unknown:
        from fcuemu.iolib.argtypes import suggest

        first = sorted(unknown)[0]
        fail(f"unknown keys {sorted(unknown)}{suggest(first, CAMPAIGN_KEYS)} (known: {', '.join(sorted(CAMPAIGN_KEYS))})")
    try:
        raw = check(raw, _schema(), path)
        for i, m in enumerate(raw.get("metric", [])):
            check_signal(m["signal"], f"{path}: metric[{i}].signal")
        for i, a in enumerate(raw.get("assert", [])):
            check_signal(a["signal"], f"{path}: assert[{i}].signal")
    except SchemaError as e:
        raise CampaignError(str(e)) from None
    here = os.path.dirname(os.path.abspath(path)) if not path.startswith("<") else os.getcwd()
    scenario_path = _resolve_scenario(str(raw["scenario"]), here, fail)
    try:
        with open(scenario_path, "rb") as f:
            base = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        fail(f"cannot read scenario {scenario_path}: {e}")
    try:
        scenario_format.parse(base, scenario_path)  # the base scenario itself, before any change
    except scenario_format.ScenarioError as e:
        raise CampaignError(f"{path}: scenario: {e}") from None
    base = embed_airframe(base, os.path.dirname(scenario_path), fail)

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
    for p, v in flatten(raw.get("overrides", {})):
        if isinstance(v, dict):
            fail(f"overrides: {p} = {v!r}: a fixed value, not a distribution")
        overrides[p] = v
    axes = [parse_axis(p, v, fail) for p, v in flatten(raw.get("vary", {}))]
    axes = [a for a in axes if a is not None]
    for a in axes:
        if a.path in overrides:
            fail(f"{a.path} is both in [overrides] and [vary]")
    for p in list(overrides) + [a.path for a in axes]:
        _check_path(p, base, fail)

    grid = grid_points([a for a in axes if a.is_grid], fail)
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
    from fcuemu.iolib.argtypes import suggest

    fail(f"scenario: no scenario {ref!r}{suggest(ref, scenario_format.list_builtin())} (a file next to the "
         f"campaign, a path, or a built-in: "
         f"{', '.join(scenario_format.list_builtin())})")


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


def _check_path(p: str, base: dict, fail) -> None:
    if p in SPECIAL_PATHS:
        return
    head, _, rest = p.partition(".")
    if head == "airframe":
        af = airframe_doc(base, base.get("airframe", "luukkonen"))
        try:
            locate(af, rest.split("."), create=False)
        except (KeyError, IndexError, TypeError):
            fail(f"{p}: the airframe has no {rest!r}")
        return
    if head == "assert":  # a run's own expectation (a failure matrix: the reaction each failure should get)
        parts = rest.split(".")
        n = len(base.get("assert", []))
        if len(parts) != 2 or not parts[0].isdigit() or int(parts[0]) >= n or parts[1] not in scenario_format.ASSERT_KEYS:
            fail(f"{p}: assert.N.FIELD with N < {n} (the scenario's assertions in file order) and FIELD one of "
                 f"{sorted(scenario_format.ASSERT_KEYS)}")
        return
    if head not in SCENARIO_KEYS or head in ("name", "description", "assert", "tolerances"):
        from fcuemu.iolib.argtypes import suggest

        heads = sorted(SCENARIO_KEYS - {"name", "description", "assert", "tolerances"}) + sorted(SPECIAL_PATHS)
        fail(f"{p}: not a path campaigns vary{suggest(p, heads) or suggest(head, heads)} (scenario keys "
             f"{sorted(SCENARIO_KEYS - {'name', 'description'})}, params.NAME, events.N.FIELD, assert.N.FIELD, "
             f"{sorted(SPECIAL_PATHS)}, airframe.SECTION.KEY)")
    if head == "params" and rest:
        from fcuemu.fcu.params.registry import all_definitions
        from fcuemu.iolib.argtypes import suggest

        if rest not in all_definitions():
            fail(f"{p}: unknown parameter {rest!r}{suggest(rest, all_definitions())}")
    if head == "params":
        if not rest:
            fail(f"{p}: name the parameter, params.NAME")
        return
    if head == "events":
        parts = rest.split(".")
        if len(parts) < 2 or not parts[0].isdigit() or int(parts[0]) >= len(base.get("events", [])):
            fail(f"{p}: events.N.FIELD with N < {len(base.get('events', []))} (the scenario's events in file order)")
