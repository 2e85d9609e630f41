"""`gcs param list / get / set / save / load / diff`."""

from __future__ import annotations

import time

from fcuemu.iolib.files import atomic_write

from ..files import paramfile
from ..protocols.params import ParamError
from ..session import EXIT_FILE, EXIT_REFUSED, EXIT_TIMEOUT, EXIT_USAGE, GcsError, Session, _clean


def _param_error(e: ParamError) -> GcsError:
    return GcsError(EXIT_TIMEOUT if e.timeout else EXIT_REFUSED, str(e), reason=e.reason)


def _fetch_all(s: Session) -> dict:
    try:
        return s.params.fetch_all(progress=lambda d, n: s.out.progress("parameters", d, n))
    except ParamError as e:
        raise _param_error(e) from None
    finally:
        s.out.end_progress()


def cmd_param_list(s: Session, a) -> dict:
    t0 = time.monotonic()
    allp = _fetch_all(s)
    elapsed = time.monotonic() - t0
    sel = [p for p in allp.values() if paramfile.matches(p.name, a.pattern)]
    width = max((len(p.name) for p in sel), default=0)
    for p in sel:
        s.out.line(f"{p.name:<{width}}  {paramfile.format_value(p.value, p.ptype)}")
    if not s.out.json and a.pattern:
        s.out.line(f"({len(sel)} of {len(allp)} parameters)")
    return {"count": len(sel), "total": len(allp), "elapsed_s": round(elapsed, 3),
            "params": {p.name: _clean(p.value) for p in sel},
            "types": {p.name: p.type_name for p in sel}}


def cmd_param_get(s: Session, a) -> dict:
    out = {}
    for name in a.names:
        try:
            p = s.params.read(name)
        except ParamError as e:
            raise _param_error(e) from None
        out[p.name] = p
        s.out.line(f"{p.name} = {paramfile.format_value(p.value, p.ptype)}"
                   + (f" ({p.type_name})" if a.verbose else ""))
    return {"params": {n: _clean(p.value) for n, p in out.items()}, "types": {n: p.type_name for n, p in out.items()}}


def cmd_param_set(s: Session, a) -> dict:
    try:
        before = s.params.read(a.name)
        p = s.params.set(a.name, a.value, before.ptype)
    except ParamError as e:
        raise _param_error(e) from None
    except ValueError as e:
        raise GcsError(EXIT_USAGE, f"param set {a.name}: {e}") from None
    s.out.line(f"{p.name} = {paramfile.format_value(p.value, p.ptype)}"
               + (f" (was {paramfile.format_value(before.value, before.ptype)})" if before.value != p.value else ""))
    return {"name": p.name, "value": _clean(p.value), "previous": _clean(before.value), "type": p.type_name}


def cmd_param_save(s: Session, a) -> dict:
    allp = _fetch_all(s)
    sel = [p for p in allp.values() if paramfile.matches(p.name, a.pattern)]
    v = s.autopilot_version()
    header = "Stack: PX4" if s.snap().get("autopilot") == "PX4" else ""
    if v is not None:
        ver = v.flight_sw_version
        header += f"\nVersion: {ver >> 24 & 0xFF}.{ver >> 16 & 0xFF}.{ver >> 8 & 0xFF}"
    text = paramfile.write_qgc([paramfile.ParamEntry(p.name, p.value, p.ptype) for p in sel], s.sysid,
                               s.link.vehicle.compid, header.strip())
    try:
        atomic_write(a.file, text)
    except OSError as e:
        raise GcsError(EXIT_FILE, f"cannot write {a.file}: {e.strerror or e}") from None
    s.out.line(f"saved {len(sel)} parameters to {a.file}")
    return {"file": a.file, "count": len(sel)}


def _preloaded(a):
    entries = getattr(a, "preloaded", {}).get("params")
    return entries if entries is not None else _load_params_file(a.file)


def _load_params_file(path: str):
    try:
        return paramfile.load(path)
    except paramfile.ParamFileError as e:
        raise GcsError(EXIT_FILE, str(e)) from None


def cmd_param_load(s: Session, a) -> dict:
    entries = _preloaded(a)
    allp = _fetch_all(s)
    changed, unchanged, failed = [], 0, []
    for e in entries:
        cur = allp.get(e.name)
        if cur is None:
            failed.append({"name": e.name, "error": "not on the vehicle"})
            s.out.warn(f"{e.name}: not on the vehicle, skipped")
            continue
        try:
            v = paramfile.coerce(e.value, cur.ptype)
        except ValueError as err:
            failed.append({"name": e.name, "error": str(err)})
            s.out.warn(f"{e.name}: {err}")
            continue
        if paramfile.same_value(cur.value, v, cur.ptype):
            unchanged += 1
            continue
        try:
            p = s.params.set(e.name, v, cur.ptype)
        except ParamError as err:
            if err.timeout:
                raise _param_error(err) from None
            failed.append({"name": e.name, "error": str(err)})
            s.out.warn(str(err))
            continue
        changed.append({"name": p.name, "value": _clean(p.value), "previous": _clean(cur.value)})
        s.out.line(f"{p.name} = {paramfile.format_value(p.value, p.ptype)} "
                   f"(was {paramfile.format_value(cur.value, cur.ptype)})")
    s.out.line(f"{len(changed)} changed, {unchanged} already equal, {len(failed)} failed")
    doc = {"file": a.file, "changed": changed, "unchanged": unchanged, "failed": failed}
    if failed:
        raise GcsError(EXIT_REFUSED, f"{len(failed)} of {len(entries)} parameters not set", **doc)
    return doc


def cmd_param_diff(s: Session, a) -> dict:
    entries = _preloaded(a)
    allp = _fetch_all(s)
    diffs = paramfile.diff({n: (p.value, p.ptype) for n, p in allp.items()}, entries)
    for d in diffs:
        ptype = allp[d["name"]].ptype if d["name"] in allp else paramfile.MAV_PARAM_TYPE_REAL32
        vv = "-" if d["vehicle"] is None else paramfile.format_value(d["vehicle"], ptype)
        s.out.line(f"{d['name']:<16}  vehicle {vv:>12}  file {d['file']!s:>12}"
                   + (f"  ({d['note']})" if d.get("note") else ""))
    s.out.line(f"{len(diffs)} of {len(entries)} parameters differ from {a.file}")
    doc = {"file": a.file, "compared": len(entries), "differences": _clean(diffs)}
    if diffs:
        doc["_exit"] = EXIT_REFUSED
    return doc
