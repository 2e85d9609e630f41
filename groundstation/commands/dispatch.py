"""Running one parsed command: a session when it needs a vehicle, the handler, its JSON document or
its error report, the exit code. The one-shot command line (../cli.py) and the shell both run here."""

from __future__ import annotations

from ..files import logs, paramfile, planfile
from ..link.errors import LinkError, VehicleLost
from ..protocols import modes
from ..protocols.mission import MissionError
from ..protocols.params import ParamError
from ..session import (EXIT_FILE, EXIT_LINK_LOST, EXIT_OK, EXIT_USAGE, GcsError, Output, Session, _clean,
                       open_session)
from .cmd_mission import _mission_error
from .cmd_params import _param_error
from .preload import preload

NO_VEHICLE = {"log", "plot", "vehicles"}


def command_label(a) -> str:
    parts = [a.command]
    for k in ("mission_command", "fence_command", "rally_command", "param_command", "signing_command",
              "snapshot_command"):
        v = getattr(a, k, None)
        if v:
            parts.append(v)
    return " ".join(parts)


def run_parsed(a, session: Session | None, out: Output) -> int:
    """Run one parsed command; print its document / error; return the exit code."""
    label = command_label(a)
    try:
        preload(a)  # files read and arguments judged before the link is opened
        if session is None and a.command not in NO_VEHICLE and not getattr(a, "no_vehicle", False):
            with _closing(open_session(a, out)) as s:
                doc = a.handler(s, a)
        else:
            if session is not None:
                session.out = out
            doc = a.handler(session, a)
        code = doc.pop("_exit", EXIT_OK) if isinstance(doc, dict) else EXIT_OK
        if out.json and not doc.pop("_no_document", False):
            out.document(_clean({"ok": code == EXIT_OK, "command": label, "exit_code": code, **doc}))
        return code
    except GcsError as e:
        return _report(out, label, e.code, str(e), e.details)
    except VehicleLost as e:
        return _report(out, label, EXIT_LINK_LOST, str(e), {})
    except LinkError as e:
        return _report(out, label, EXIT_LINK_LOST, str(e), {})
    except MissionError as e:
        g = _mission_error(e)
        return _report(out, label, g.code, str(g), g.details)
    except ParamError as e:
        g = _param_error(e)
        return _report(out, label, g.code, str(g), g.details)
    except (planfile.PlanError, paramfile.ParamFileError, logs.LogError) as e:
        return _report(out, label, EXIT_FILE, str(e), {})
    except modes.UnknownMode as e:
        return _report(out, label, EXIT_USAGE, str(e), {})
    finally:
        out.end_progress()


class _closing:
    def __init__(self, s: Session):
        self.s = s

    def __enter__(self):
        return self.s

    def __exit__(self, *exc):
        self.s.link.close()
        return False


def _report(out: Output, label: str, code: int, message: str, details: dict) -> int:
    if out.json:
        out.document(_clean({**details, "ok": False, "command": label, "exit_code": code, "error": message}))
    else:
        out.warn(f"{label}: {message}")
        vehicles = details.get("vehicles")
        if vehicles:
            for v in vehicles:
                out.err.write(f"  sysid {v.get('sysid')}: {v.get('autopilot') or '?'} {v.get('vehicle_type') or ''} "
                              f"{v.get('mode') or ''}\n")
    return code
