"""`gcs signing setup / disable / key`: MAVLink 2 signing on the vehicle and the local key."""

from __future__ import annotations

import os
import time

from pymavlink.dialects.v20 import common as mavlink

from fcuemu.iolib.signing import timestamp_now

from ..files import keyfile
from ..session import EXIT_FILE, EXIT_REFUSED, EXIT_USAGE, GcsError, Output, Session


def _new_key(a) -> bytes:
    if getattr(a, "passphrase", None):
        return keyfile.key_from_passphrase(a.passphrase)
    if getattr(a, "key", None):
        try:
            return keyfile.key_from_text(a.key)
        except keyfile.SigningKeyError as e:
            raise GcsError(EXIT_FILE, str(e)) from None
    return os.urandom(keyfile.KEY_LEN)


def _key_path(a) -> str:
    return getattr(a, "key_file", None) or keyfile.default_key_file()


def cmd_signing_setup(s: Session, a) -> dict:
    """SETUP_SIGNING with a new key; success = frames from the vehicle signed with it."""
    link = s.link
    key = _new_key(a)
    v = link.vehicle
    ts = timestamp_now()
    t0 = time.monotonic()
    # Packed once with what we sign with now (an old key, or nothing): a repeat is the same frame. We keep
    # our old key until a frame signed with the new one arrives, so the vehicle's refusal can still be read.
    frame = link.send_packed(mavlink.MAVLink_setup_signing_message(v.sysid, v.compid, list(key), ts))
    link.start_probe(key)
    ok = False
    try:
        for attempt in range(a.tries):
            if attempt:
                link.send_bytes(frame)
            ok = link.wait_for(lambda: link.probe_ok, a.timeout / a.tries)
            if ok:
                break
    finally:
        link.start_probe(None)
    if ok:
        link.set_signing(key)
    else:
        texts = [t for t in _recent_texts(s) if "SETUP_SIGNING" in t or "signing" in t.lower()]
        why = texts[-1] if texts else ("no answer; SETUP_SIGNING is accepted only on a trusted link: serial, "
                                       "or an fcu link spec with 'trusted'")
        raise GcsError(EXIT_REFUSED, f"the vehicle did not start signing with the new key: {why}",
                       reason=texts[-1] if texts else None, statustexts=texts)
    path = None
    if not a.no_save:
        path = _key_path(a)
        try:
            keyfile.write_key_file(path, key)
        except OSError as e:
            raise GcsError(EXIT_FILE, f"signing is on, but the key could not be saved to {path}: {e}") from None
    fp = keyfile.fingerprint(key)
    s.out.line(f"signing on: key {fp}" + (f", saved to {path}" if path else " (not saved: --no-save)")
               + f" ({time.monotonic() - t0:.2f} s)")
    if a.show:
        s.out.line(key.hex())
    doc = {"signing": True, "fingerprint": fp, "key_file": path}
    if a.show:
        doc["key"] = key.hex()
    return doc


def _recent_texts(s: Session) -> list:
    with s.link.cond:
        return [t.text for t in s.link.vehicle.texts]


def cmd_signing_disable(s: Session, a) -> dict:
    """SETUP_SIGNING with an all-zero key and timestamp 0 (signed with our key); success = unsigned frames."""
    link = s.link
    if link.signing_key is None:
        raise GcsError(EXIT_USAGE, "no signing key in this session (the vehicle would refuse an unsigned request); "
                                   "give --signing-key or set one with `gcs signing key`")
    v = link.vehicle
    frame = link.send_packed(mavlink.MAVLink_setup_signing_message(v.sysid, v.compid, [0] * 32, 0))
    with link.cond:
        mark = link.unsigned_from_vehicle
    ok = False
    for attempt in range(a.tries):
        if attempt:
            link.send_bytes(frame)
        ok = link.wait_for(lambda: link.unsigned_from_vehicle > mark, a.timeout / a.tries)
        if ok:
            break
    if not ok:
        texts = [t for t in _recent_texts(s) if "SETUP_SIGNING" in t or "signing" in t.lower()]
        why = texts[-1] if texts else "no answer; SETUP_SIGNING is accepted only on a trusted link"
        raise GcsError(EXIT_REFUSED, f"the vehicle kept signing: {why}", reason=texts[-1] if texts else None,
                       statustexts=texts)
    link.set_signing(None)
    removed = None
    if not a.keep_key:
        path = _key_path(a)
        if os.path.exists(path):
            os.unlink(path)
            removed = path
    s.out.line("signing off" + (f"; removed {removed}" if removed else ""))
    return {"signing": False, "removed_key_file": removed}


def cmd_signing_key(s: Session | None, a) -> dict:
    """The local key: show it, set it (KEY / --passphrase / --generate), or --clear it. No vehicle needed."""
    out = s.out if s is not None else Output(a.json)
    path = _key_path(a)
    if a.clear:
        existed = os.path.exists(path)
        if existed:
            os.unlink(path)
        out.line(f"removed {path}" if existed else f"no key file at {path}")
        return {"key_file": path, "removed": existed}
    if a.key or a.passphrase or a.generate:
        key = _new_key(a)
        try:
            keyfile.write_key_file(path, key)
        except OSError as e:
            raise GcsError(EXIT_FILE, f"cannot write {path}: {e}") from None
        if s is not None:
            s.link.set_signing(key)
        out.line(f"key {keyfile.fingerprint(key)} saved to {path}")
        if a.show:
            out.line(key.hex())
        return {"key_file": path, "fingerprint": keyfile.fingerprint(key), **({"key": key.hex()} if a.show else {})}
    try:
        key, source = keyfile.session_key(getattr(a, "signing_key", None), getattr(a, "no_signing", False))
    except keyfile.SigningKeyError as e:
        raise GcsError(EXIT_FILE, str(e)) from None
    if key is None:
        out.line(f"no signing key ({source}); key file: {path}")
    else:
        out.line(f"key {keyfile.fingerprint(key)} from {source}")
        if a.show:
            out.line(key.hex())
    doc = {"key_file": path, "source": source, "fingerprint": keyfile.fingerprint(key)}
    if a.show and key is not None:
        doc["key"] = key.hex()
    return doc
