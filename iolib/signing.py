"""MAVLink 2 signing helpers on top of pymavlink's (which does all the signing and checking)."""

from __future__ import annotations

import hashlib
import time

from .wire import SIGNING_EPOCH_S

KEY_LEN = 32  # bytes: a MAVLink 2 signing secret key


def timestamp_now() -> int:
    """The host clock as a MAVLink 2 signing timestamp (10 us units since the signing epoch)."""
    return int(max(0.0, time.time() - SIGNING_EPOCH_S) * 100_000)


def fingerprint(key: bytes | None) -> str | None:
    """A short public name for a key (8 hex digits of its SHA-256), None without a key."""
    return hashlib.sha256(key).hexdigest()[:8] if key else None


def key_from_passphrase(text: str) -> bytes:
    return hashlib.sha256(text.encode("utf-8")).digest()


def key_from_text(text: str, error: type[Exception] = ValueError) -> bytes:
    """64 hex digits -> those 32 bytes; anything else is a passphrase -> SHA-256(passphrase).
    An empty text raises `error`."""
    t = text.strip()
    if len(t) == 2 * KEY_LEN:
        try:
            return bytes.fromhex(t)
        except ValueError:
            pass
    if not t:
        raise error("an empty signing key")
    return key_from_passphrase(t)


def check_signature_keeping_streams(mav, msgbuf, src_system, src_component) -> bool:
    """pymavlink's check_signature, but a frame that fails it leaves the replay state as it was.

    pymavlink records a frame's timestamp for its stream before it compares the signature,
    so one forged (or bit-damaged) frame with a far-future timestamp would make every later
    genuine frame of that stream look like a replay. The check itself stays pymavlink's.
    Install per codec: ``mav.check_signature = functools.partial(check_signature_keeping_streams, mav)``.
    """
    key = (msgbuf[-13], src_system, src_component)
    streams = mav.signing.stream_timestamps
    had, before = key in streams, streams.get(key)
    ok = type(mav).check_signature(mav, msgbuf, src_system, src_component)
    if not ok:
        if had:
            streams[key] = before
        else:
            streams.pop(key, None)
    return ok
