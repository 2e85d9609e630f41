"""`python -m fcuemu.tools.campaign.rayhead CPUS TEMP_DIR`: a one-node Ray for one campaign, in its own session.

The campaign (the Ray driver) starts this process with `start_new_session`, so a terminal's
Ctrl-C reaches the driver only, which then stops the runs and this head in order. Here
`ray.init()` starts the node (GCS, raylet, workers: all this session's, every port the kernel's
choice, every address the loopback), then reports `@fcuemu {"event": "ready", "address": ...}`
and waits for EOF on stdin. On EOF, SIGTERM, or the driver's death (PR_SET_PDEATHSIG via
FCUEMU_PARENT_PID) it SIGKILLs its whole session: nothing of the node outlives the campaign.
(`ray start --head` would also open its client server on a fixed port, 10001.)
"""

from __future__ import annotations

import json
import os
import signal
import sys


def _end(*_) -> None:
    from fcuemu.tools.campaign.execute import kill_session

    kill_session(os.getsid(0))  # this session: every process Ray started (in any group), then us


def main(argv: list[str]) -> int:
    from fcuemu.tools.child import die_with_parent

    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _end)
    cpus, temp_dir = int(argv[0]), argv[1]
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # one node: loopback addresses only
    import logging

    import ray

    ray.init(num_cpus=cpus, include_dashboard=False, logging_level=logging.WARNING, log_to_driver=False,
             _temp_dir=temp_dir)
    address = ray.get_runtime_context().gcs_address
    sys.stdout.write("@fcuemu " + json.dumps({"event": "ready", "address": address, "pid": os.getpid()}) + "\n")
    sys.stdout.flush()
    try:
        while sys.stdin.buffer.read(4096):
            pass
    finally:
        _end()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
