"""A loaded campaign and its deterministic expansion into self-contained run descriptions.

`Campaign.expand()`: runs = grid points x samples, index = grid_point * samples + sample; each run's
`spec` (`build_run`) is everything the run process needs (resolved scenario, airframe document,
firmware parameters, metrics), its id `<index>-<digest>` the digest of what decides its result.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
from dataclasses import dataclass, field

from ..scenario import format as scenario_format
from .axes import draw
from .documents import airframe_doc, airframe_name, airframe_value, locate, nominal_firmware_params, set_value

SPECIAL_PATHS = {"wind.speed_m_s", "wind.from_deg", "noise_scale", "airframe"}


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
        draws = [{a.path: draw(a, self.seed, s) for a in random_axes} for s in range(self.samples)]
        out = []
        for g, point in enumerate(self.grid):
            for s in range(self.samples):
                index = g * self.samples + s
                varied = {**point, **draws[s]}
                try:
                    spec = build_run(self, {**self.overrides, **varied})
                except (scenario_format.ScenarioError, ValueError, TypeError, KeyError, IndexError) as e:
                    what = ", ".join(f"{k} = {v!r}" for k, v in varied.items()) or "no varied values"
                    raise ValueError(f"run {index} ({what}): {e}") from None
                digest = hashlib.sha256(_canonical({k: spec[k] for k in ("scenario", "airframe", "mode", "metrics",
                                                                          "firmware_params", "start_from_sha256")
                                                    if k in spec}).encode())
                run_id = f"{index:05d}-{digest.hexdigest()[:8]}"
                spec.update(run_id=run_id, index=index, varied=varied, campaign=self.name)
                out.append(RunSpec(run_id, index, g, s, varied, spec))
        return out


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


def build_run(c: Campaign, assignments: dict) -> dict:
    """The self-contained run description: resolved scenario raw document, airframe document, metrics."""
    sc = copy.deepcopy(c.base)
    if "start_from" not in sc:  # from a snapshot, home and wind are the snapshot's unless given
        sc.setdefault("wind_ned_m_s", [0.0, 0.0, 0.0])
        sc.setdefault("home", list(scenario_format.Scenario.home))
    af_choice = sc.get("airframe", "luukkonen")
    if "airframe" in assignments:
        af_choice = airframe_value(c.path, assignments["airframe"])
    af_base_name = airframe_name(af_choice)
    af_edits = {p[len("airframe."):]: v for p, v in assignments.items() if p.startswith("airframe.")}
    noise_scale = assignments.get("noise_scale")
    for p, v in assignments.items():
        if p in SPECIAL_PATHS or p.startswith("airframe."):
            continue
        parts = p.split(".")
        node, key = locate(sc, parts, create=True) if parts[0] != "params" else (sc.setdefault("params", {}),
                                                                                   ".".join(parts[1:]))
        node[key] = copy.deepcopy(v)
    if "wind.speed_m_s" in assignments or "wind.from_deg" in assignments:
        wind = [float(x) for x in sc.get("wind_ned_m_s", (0.0, 0.0, 0.0))]
        speed0 = math.hypot(wind[0], wind[1])
        from0 = math.degrees(math.atan2(-wind[1], -wind[0])) if speed0 > 0 else 0.0
        speed = float(assignments.get("wind.speed_m_s", speed0))
        frm = math.radians(float(assignments.get("wind.from_deg", from0)))
        sc["wind_ned_m_s"] = [-speed * math.cos(frm), -speed * math.sin(frm), wind[2]]
    sc["assert"] = list(sc.get("assert", [])) + copy.deepcopy(c.extra_asserts)

    airframe = None  # None: a stock airframe by name (sc["airframe"])
    firmware_params = {}
    if isinstance(af_choice, dict) or af_edits or noise_scale is not None:
        doc = airframe_doc(c.base, af_choice)
        for sub, v in af_edits.items():
            node, key = locate(doc, sub.split("."), create=False)
            set_value(node, key, v)
        if noise_scale is not None:
            for sensor in doc.get("sensors", {}).values():
                for k in list(sensor):
                    if k.startswith("noise_std"):
                        cur = sensor[k]["value"] if isinstance(sensor[k], dict) else sensor[k]
                        set_value(sensor, k, float(cur) * float(noise_scale))
        from fcuemu.sim.airframe import parse_airframe

        parse_airframe(doc, f"{af_base_name} (as the campaign changes it)")  # the sim would refuse it: say so now
        airframe = {"name": af_base_name, "toml": doc}
        if (af_edits or noise_scale is not None) and c.firmware_airframe == "nominal":
            firmware_params = nominal_firmware_params(c.base, af_choice, doc)
        sc["airframe"] = af_base_name
    else:
        sc["airframe"] = str(af_choice)
    # Nominal firmware configuration: parameters the user set explicitly still win.
    firmware_params = {k: v for k, v in firmware_params.items() if k not in sc.get("params", {})}
    parsed = scenario_format.parse({**sc, "airframe": sc["airframe"]}, c.scenario_path)  # validates
    out = {"scenario": sc, "airframe": airframe, "firmware_params": firmware_params, "mode": c.mode,
           "metrics": copy.deepcopy(c.metrics), "steps": c.steps, "timeout_s": c.timeout_s,
           "scenario_path": c.scenario_path}
    if parsed.start_from:  # the runs fan out from a snapshot: its contents decide the results too
        with open(parsed.start_from, "rb") as f:
            out["start_from_sha256"] = hashlib.sha256(f.read()).hexdigest()
    return out
