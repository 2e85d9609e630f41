"""`gcs signing key`: the local key, without a vehicle."""

import json

from fcuemu.groundstation import cli
from fcuemu.groundstation.files import keyfile as signing

KEY = bytes(range(32))


def test_gcs_signing_key_sets_shows_and_clears_without_a_vehicle(keyfile, capsys):
    assert cli.main(["--json", "signing", "key"]) == 0
    assert json.loads(capsys.readouterr().out)["fingerprint"] is None
    assert cli.main(["signing", "key", KEY.hex()]) == 0
    assert keyfile.read_text().strip() == KEY.hex() and signing.fingerprint(KEY) in capsys.readouterr().out
    assert cli.main(["--json", "signing", "key", "--show"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["key"] == KEY.hex() and doc["fingerprint"] == signing.fingerprint(KEY)
    assert cli.main(["signing", "key", "--generate"]) == 0
    assert keyfile.read_text().strip() != KEY.hex()
    assert cli.main(["signing", "key", "--clear"]) == 0
    assert not keyfile.exists()
