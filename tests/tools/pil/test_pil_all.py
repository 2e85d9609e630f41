"""`fcuemu pil --all`: every built-in scenario, MIL against PIL, in parallel (the CI acceptance)."""

import json
import subprocess
import sys

from fcuemu.tools.scenario import list_builtin


def test_pil_all_builtin_scenarios_pass(tmp_path):
    rep = tmp_path / "rep"
    r = subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "pil", "--all", "--jobs", "2", "--report", str(rep),
                        "--junit", str(tmp_path / "all.xml")], capture_output=True, text=True, timeout=900)
    print(r.stdout)
    assert r.returncode == 0, r.stdout + r.stderr[-3000:]
    summary = json.loads((rep / "summary.json").read_text())
    assert {s["scenario"] for s in summary} == set(list_builtin())
    assert all(s["passed"] for s in summary)
