"""MAVLink 2 signing keys on the ground side: parsing, the key file, which key a session uses.

Signing authenticates frames and stops replays; it does not encrypt (anyone on the link can
read everything). pymavlink signs and checks (`link/signing.py`); this module only finds the key:
`--signing-key KEY` (64 hex digits, a passphrase whose SHA-256 is the key, as MAVProxy's
`signing setup`, or @FILE), else `$GCS_SIGNING_KEY`, else the key file written by
`gcs signing setup` / `gcs signing key` (`$GCS_SIGNING_KEY_FILE`, default
`~/.local/state/gcs/signing.key`: one line of hex, mode 0600), unless `--no-signing`.
"""

from __future__ import annotations

import os

from fcuemu.iolib.files import atomic_write
from fcuemu.iolib.signing import KEY_LEN, fingerprint, key_from_passphrase  # noqa: F401  (for the gcs commands)
from fcuemu.iolib.signing import key_from_text as shared_key_from_text



class SigningKeyError(ValueError):
    pass


def key_from_text(text: str) -> bytes:
    """64 hex digits -> those bytes; @FILE -> the key in FILE; anything else -> SHA-256(passphrase)."""
    t = text.strip()
    if t.startswith("@"):
        return read_key_file(t[1:])
    return shared_key_from_text(t, SigningKeyError)


def default_key_file() -> str:
    env = os.environ.get("GCS_SIGNING_KEY_FILE")
    if env:
        return env
    state = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    return os.path.join(state, "gcs", "signing.key")


def read_key_file(path: str) -> bytes:
    try:
        with open(path, encoding="ascii") as f:
            text = f.read().strip()
    except OSError as e:
        raise SigningKeyError(f"cannot read the signing key file {path}: {e.strerror or e}") from None
    try:
        key = bytes.fromhex(text)
    except ValueError:
        raise SigningKeyError(f"signing key file {path}: not hex") from None
    if len(key) != KEY_LEN:
        raise SigningKeyError(f"signing key file {path}: {len(key)} bytes, a key has {KEY_LEN}")
    return key


def write_key_file(path: str, key: bytes) -> None:
    """Atomically (temporary file + rename), readable by the owner only."""
    atomic_write(path, key.hex() + "\n", mode=0o600)


def session_key(arg: str | None, no_signing: bool) -> tuple[bytes | None, str]:
    """(key or None, where it came from) for a session."""
    if no_signing:
        return None, "off (--no-signing)"
    if arg:
        return key_from_text(arg), "--signing-key"
    env = os.environ.get("GCS_SIGNING_KEY")
    if env:
        return key_from_text(env), "$GCS_SIGNING_KEY"
    path = default_key_file()
    if os.path.exists(path):
        return read_key_file(path), path
    return None, "none"
