"""The TOML documents a campaign run is built from, and the airframe's.

Dotted paths into a document (`locate`), an airframe as its raw document (a stock name or a file,
embedded so that a run is self-contained), an edited value that says where it came from, and the
firmware parameters that keep a perturbed plant's firmware configured for the nominal airframe.
"""

from __future__ import annotations

import copy
import os
import tomllib


def stock_airframes() -> list:
    from fcuemu.sim.airframe import list_airframes

    return list_airframes()


def embed_airframe(base: dict, scenario_dir: str, fail) -> dict:
    """A scenario whose airframe is a file: keep the file's content (runs are self-contained)."""
    af = str(base.get("airframe", "luukkonen"))
    base = copy.deepcopy(base)
    if af in stock_airframes():
        return base
    for cand in (af, os.path.join(scenario_dir, af)):
        if os.path.isfile(cand):
            with open(cand, "rb") as f:
                base["airframe"] = {"file": os.path.abspath(cand), "toml": tomllib.load(f)}
            return base
    fail(f"scenario airframe {af!r}: neither a stock airframe nor a file")


def airframe_value(campaign_path: str, v):
    """A varied airframe: a stock name stays a name; a file is embedded (runs are self-contained)."""
    if isinstance(v, dict) or str(v) in stock_airframes():
        return v
    for cand in (os.path.join(os.path.dirname(os.path.abspath(campaign_path)), str(v)), str(v)):
        if os.path.isfile(cand):
            with open(cand, "rb") as f:
                return {"file": os.path.abspath(cand), "toml": tomllib.load(f)}
    raise ValueError(f"airframe {v!r}: neither a stock airframe nor a file")


def airframe_name(af) -> str:
    if isinstance(af, dict):
        return os.path.splitext(os.path.basename(af["file"]))[0]
    return os.path.splitext(os.path.basename(str(af)))[0]


def airframe_doc(base: dict, af) -> dict:
    """The raw TOML document of an airframe: a stock name or an embedded file."""
    if isinstance(af, dict):
        return copy.deepcopy(af["toml"])
    from fcuemu.sim.airframe import AIRFRAME_DIR

    path = af if os.path.isfile(str(af)) else os.path.join(AIRFRAME_DIR, f"{af}.toml")
    with open(path, "rb") as f:
        return tomllib.load(f)


def locate(doc, parts: list, create: bool):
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


def set_value(node, key, value) -> None:
    """Airframe values are { value = ..., source = ... } tables: set the value, say where it came from."""
    cur = node[key]
    if isinstance(cur, dict) and "value" in cur:
        node[key] = {**cur, "value": value, "source": f"campaign override (was {cur['value']!r}: {cur.get('source', '')})"}
    else:
        node[key] = value


def nominal_firmware_params(base: dict, af_choice, perturbed_doc: dict) -> dict:
    """The firmware's airframe-derived parameters from the unperturbed airframe, where they differ.

    The launcher derives the firmware's model (inertia, rotor geometry, hover thrust) from
    the plant's airframe file; a robustness campaign perturbs the plant, not what the firmware
    was configured for, so those parameters are pinned to the nominal airframe's values."""
    from fcuemu.sim.airframe import parse_airframe

    from ..airframes import fcu_defaults

    nominal = fcu_defaults(parse_airframe(airframe_doc(base, af_choice)))
    perturbed = fcu_defaults(parse_airframe(perturbed_doc))
    return {k: v for k, v in nominal.items() if perturbed.get(k) != v}
