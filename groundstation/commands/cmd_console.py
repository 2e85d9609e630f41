"""`gcs nsh [LINE...]`: the vehicle's MAVLink shell (PX4's nsh), one command per argument or interactively."""

from __future__ import annotations

import sys

from ..protocols.console import ConsoleClient, ConsoleTimeout
from ..session import EXIT_TIMEOUT, GcsError, Session


def cmd_nsh(s: Session, a) -> dict:
    console = ConsoleClient(s.link)
    results = []
    try:
        if a.lines:
            for line in a.lines:
                out = console.run(line, a.timeout)
                s.out.line(out)
                results.append({"command": line, "output": out})
        else:  # interactive: lines from stdin until EOF
            sys.stdout.write(console.open(a.timeout))
            sys.stdout.flush()
            for line in sys.stdin:
                line = line.rstrip("\n")
                if line.strip() in ("exit", "quit"):
                    break
                out = console.run(line, a.timeout)
                sys.stdout.write((out + "\n" if out else "") + "nsh> ")
                sys.stdout.flush()
                results.append({"command": line, "output": out})
    except ConsoleTimeout as e:
        raise GcsError(EXIT_TIMEOUT, str(e)) from None
    finally:
        console.close()
    return {"commands": results}
