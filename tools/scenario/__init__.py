"""Scenarios: one TOML format and one loader for `sitl --scenario`, `pil` and `campaign`.

A built-in scenario is just a file in `builtin/`. See README.md for the format.
"""

from .format import Scenario, ScenarioError, load, list_builtin

__all__ = ["Scenario", "ScenarioError", "load", "list_builtin"]
