"""The command line's shape, shared by the parser (../cli.py) and the shell: the command tree
(every command and its sub-commands), the argparse class and the usage error it raises."""

from __future__ import annotations

import argparse

COMMAND_TREE = {
    "status": None, "watch": None, "arm": None, "disarm": None, "takeoff": None, "land": None, "rtl": None,
    "hold": None, "mode": None, "goto": None, "link": None, "wait": None, "vehicles": None,
    "log": ["list", "last", "info"],
    "plot": None, "shell": None, "nsh": None,
    "mission": ["upload", "download", "clear", "start", "status"],
    "signing": ["setup", "key", "disable"],
    "param": ["list", "get", "set", "save", "load", "diff"],
}


class UsageError(Exception):
    pass


class Parser(argparse.ArgumentParser):
    """argparse that raises instead of exiting with status 2 (2 means 'no vehicle' here)."""

    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")
