"""The command line's shape, shared by the parser (../cli.py) and the shell: the command tree
(every command and its sub-commands), the argparse class and the usage error it raises."""

from __future__ import annotations

import argparse

from fcuemu.iolib.argtypes import raise_usage

COMMAND_TREE = {
    "status": None, "watch": None, "arm": None, "disarm": None, "takeoff": None, "land": None, "rtl": None,
    "hold": None, "mode": None, "goto": None, "link": None, "wait": None, "vehicles": None,
    "log": ["list", "last", "info"],
    "plot": None, "shell": None, "nsh": None,
    "mission": ["upload", "download", "clear", "start", "status"],
    "fence": ["upload", "download", "clear"],
    "rally": ["upload", "download", "clear"],
    "signing": ["setup", "key", "disable"],
    "param": ["list", "get", "set", "save", "load", "diff"],
    "snapshot": ["save", "load", "reset"],
}


class UsageError(Exception):
    pass


class Parser(argparse.ArgumentParser):
    """argparse that raises instead of exiting with status 2 (2 means 'no vehicle' here)."""

    def error(self, message):
        raise_usage(self, message, UsageError)  # one line, with a "did you mean" where one is close
