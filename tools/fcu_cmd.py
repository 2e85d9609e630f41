"""`fcuemu fcu`: run the firmware process alone, for custom wiring.

Adds `--airframe NAME|FILE` to the fcu's own options: the firmware's model
parameters (mass, inertia, rotor geometry) and gains are derived from the plant's
airframe file, as `fcuemu sitl` does.
"""

from __future__ import annotations

import json
import os
import tempfile

from fcuemu.fcu.__main__ import add_arguments as _fcu_arguments
from fcuemu.fcu.__main__ import run as _fcu_run


def add_arguments(p) -> None:
    from .airframes import airframe_arg

    _fcu_arguments(p)
    p.add_argument("--airframe", default="luukkonen", type=airframe_arg,
                   help="airframe whose model and gains the firmware uses")


def run(args) -> int:
    from .airframes import fcu_defaults

    if args.defaults is not None:
        return _fcu_run(args)
    fd, path = tempfile.mkstemp(prefix="fcuemu-defaults-", suffix=".json")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(fcu_defaults(args.airframe), f)
        args.defaults = path
        if args.airframe_name == "custom":
            args.airframe_name = os.path.splitext(os.path.basename(args.airframe))[0]
        return _fcu_run(args)
    finally:
        os.unlink(path)  # read at start; no file is left behind
