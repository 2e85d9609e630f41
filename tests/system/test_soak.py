"""`fcuemu soak --quick`: every part of the soak end to end (fuzz and flood at each port, forged commands,
kill -9 and SIGSTOP of the processes, writes interrupted by kill -9 and by a full disk), small, so the
command that produces RELIABILITY.md cannot rot. The full soak is not part of the suite."""

import json
import os
import subprocess
import sys

import pytest


@pytest.mark.timeout(600)
def test_the_quick_soak_runs_every_part_and_every_requirement_holds(tmp_path):
    md, js = tmp_path / "RELIABILITY.md", tmp_path / "soak.json"
    p = subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "soak", "--quick", "--out", str(md), "--json",
                        str(js)], capture_output=True, text=True, timeout=550, env=dict(os.environ, TMPDIR=str(tmp_path)))
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "Traceback" not in p.stdout + p.stderr
    r = json.loads(js.read_text())
    assert r["ok"]
    phases = {row["phase"] for row in r["traffic"]}
    assert phases == {"calm (baseline)", "fuzz api", "fuzz gcs", "fuzz gcs over serial", "fuzz hil from a stranger",
                      "flood of valid messages"}
    for row in r["traffic"]:
        assert row["alive"] and row["answered"], row
        assert row["phase"].startswith("calm") or row["frames"] >= 2000, row
        assert row["alt_error_m"] < 0.5 and row["drift_m"] < 0.5, row  # still hovering at 5 m
    fuzzed = [row for row in r["traffic"] if row["phase"] in ("fuzz api", "fuzz gcs", "fuzz gcs over serial")]
    assert all(row["fcu_rx_bad"] > 0 and row["fcu_rx_msgs"] > 0 for row in fuzzed)  # it did parse the fuzz
    s = r["signing"]
    assert s["forged_accepted"] == 0 and s["forged"] >= 600
    assert s["batches"]["control (signed)"]["answered"] == s["batches"]["control (signed)"]["sent"]
    assert all(pair["ok"] == pair["cycles"] and pair["tracebacks"] == 0 for pair in r["faults"]["pairs"].values())
    w = r["writes"]
    assert w["parameters"]["ok"] and w["keys"]["ok"] and w["missions"]["ok"]
    assert w["parameters"]["sets"] > 0 and w["keys"]["keys"] > 0
    assert w["full disk"]["ok"] and all(row["ok"] for row in w["full disk"]["rows"].values())
    text = md.read_text()
    for section in ("## Fuzz and flood", "## Signing", "## Processes killed and frozen", "## Writes interrupted",
                    "forged commands accepted"):
        assert section in text
