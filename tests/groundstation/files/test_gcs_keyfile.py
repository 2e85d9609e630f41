"""The signing key on the ground side: parsing, the key file, which key a session uses."""

import os
import stat

import pytest

from fcuemu.groundstation.files import keyfile as signing

KEY = bytes(range(32))


def test_keys_hex_passphrase_or_file(tmp_path):
    assert signing.key_from_text(KEY.hex()) == KEY
    assert signing.key_from_text("secret words") == signing.key_from_passphrase("secret words")
    f = tmp_path / "k"
    signing.write_key_file(str(f), KEY)
    assert signing.key_from_text(f"@{f}") == KEY
    assert stat.S_IMODE(os.stat(f).st_mode) == 0o600
    f.write_text("abcd\n")
    with pytest.raises(signing.SigningKeyError, match="2 bytes"):
        signing.read_key_file(str(f))


def test_which_key_a_session_uses(keyfile, monkeypatch):
    assert signing.session_key(None, False) == (None, "none")
    signing.write_key_file(str(keyfile), KEY)
    assert signing.session_key(None, False) == (KEY, str(keyfile))
    monkeypatch.setenv("GCS_SIGNING_KEY", "env passphrase")
    assert signing.session_key(None, False)[1] == "$GCS_SIGNING_KEY"
    assert signing.session_key(KEY.hex(), False) == (KEY, "--signing-key")
    assert signing.session_key(KEY.hex(), True) == (None, "off (--no-signing)")
