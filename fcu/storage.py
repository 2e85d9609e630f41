"""The vehicle's per-instance state folder: PX4 SITL's rootfs, with its SD card at /fs/microsd.

    <state-dir>/
      rootfs/                      what MAVLink FTP serves as "/"
        fs/microsd/                PX4_STORAGEDIR: the SD card
          params                   the parameter file (saved atomically after every change)
          log/YYYY-MM-DD/HH_MM_SS.ulg   one ULog per armed flight
      signing.json                 the MAVLink 2 signing key and timestamp (outside the FTP root)

It survives restarts as PX4 SITL's build rootfs does: parameters and logs of an earlier run
are there in the next one. A vehicle without a state folder has no SD card: no parameter
file (unless --params), no flight logs, nothing for FTP to serve.
"""

from __future__ import annotations

import os
import shutil

SD_CARD = ("fs", "microsd")  # PX4's mount point of the SD card, below the root


class StateDir:
    def __init__(self, path: str):
        self.path = os.path.abspath(path)
        self.rootfs = os.path.join(self.path, "rootfs")
        self.storage = os.path.join(self.rootfs, *SD_CARD)
        self.log_dir = os.path.join(self.storage, "log")
        self.params_file = os.path.join(self.storage, "params")
        self.signing_file = os.path.join(self.path, "signing.json")

    def create(self) -> "StateDir":
        """Make the folders (a first start); an existing folder is used as it is."""
        for d in (self.path, self.log_dir):
            os.makedirs(d, exist_ok=True)
        return self

    def clean(self) -> None:
        """Remove everything: the next start is a new vehicle (default parameters, no logs)."""
        shutil.rmtree(self.path, ignore_errors=True)


def default_state_dir(instance: int | str) -> str:
    """$XDG_STATE_HOME/fcuemu/instance-N (default ~/.local/state/fcuemu/instance-N); `instance` may be a
    "{instance}" placeholder for a launcher that learns the number later."""
    base = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    return os.path.join(base, "fcuemu", f"instance-{instance}")
