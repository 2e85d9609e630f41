"""Parameter files: read strictly (nothing applied from a file with a problem), and a change the file
cannot take (a full disk) refused whole: the old value in memory and the old file on disk."""

import json
import re
import subprocess
import sys

import pytest

from fcuemu.fcu.params import ParamError, ParamRegistry
from fcuemu.fcu.params.registry import read_param_file


@pytest.mark.parametrize("content,message", [
    ({"MPC_XY_PP": 1.0}, "MPC_XY_PP: unknown parameter (did you mean 'MPC_XY_P'?)"),
    ({"format": "fcuemu-params-1", "params": {"MPC_XY_P": 100.0}}, "params.MPC_XY_P: 100 out of range"),
    ({"MPC_XY_P": "fast"}, "MPC_XY_P: must be a number"),
    ({"MPC_XY_P": True}, "MPC_XY_P: must be a number"),
    ({"COM_FAST_START": 0.5}, "not an integer"),
    ({"format": "other", "params": {}}, "format: 'other'"),
    ({"params": {}, "extra": 1}, "extra: unknown key"),
    ([1, 2], "expected a JSON object"),
])
def test_a_bad_parameter_file_is_refused_whole_naming_the_entry(tmp_path, content, message):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(content))
    reg = ParamRegistry()
    before = dict((n, reg.get(n)) for n in reg.names())
    with pytest.raises(ParamError, match=re.escape(message)) as e:
        reg.bind_file(str(path))
    assert str(path) in str(e.value)
    assert {n: reg.get(n) for n in reg.names()} == before
    assert json.loads(path.read_text()) == content  # not rewritten


def test_not_json_and_a_directory(tmp_path):
    (tmp_path / "p.json").write_text('{"MPC_XY_P": 1.0')
    with pytest.raises(ParamError, match="not valid JSON"):
        read_param_file(str(tmp_path / "p.json"), ParamRegistry().defs)
    with pytest.raises(ParamError, match="a directory"):
        read_param_file(str(tmp_path), ParamRegistry().defs)


FULL_DISK = r"""
import json, resource, signal, sys
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.params.registry import ParamSaveError
path = sys.argv[1]
reg = ParamRegistry()
reg.bind_file(path)
reg.set("MPC_XY_VEL_MAX", 5.0)
before = open(path).read()
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (len(before) - 1, resource.RLIM_INFINITY))  # the file no longer fits
try:
    reg.set("MPC_XY_VEL_MAX", 6.0)
except ParamSaveError as e:
    print(json.dumps({"error": str(e), "value": reg.get("MPC_XY_VEL_MAX"), "same_file": open(path).read() == before}))
"""


def test_a_set_the_file_cannot_take_is_refused_and_changes_nothing(tmp_path):
    path = tmp_path / "vehicle.params.json"
    p = subprocess.run([sys.executable, "-c", FULL_DISK, str(path)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert "MPC_XY_VEL_MAX: not set: cannot write the parameter file" in r["error"] and "File too large" in r["error"]
    assert r["value"] == 5.0 and r["same_file"]
