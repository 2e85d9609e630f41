"""Parameters: one registry of typed, bounded, documented values (PX4 names where PX4 has one)."""

from .registry import ParamDef, ParamError, ParamRegistry, define, INT32, REAL32

__all__ = ["ParamDef", "ParamError", "ParamRegistry", "define", "INT32", "REAL32"]
