"""`fcuemu fcu`: the firmware alone, its airframe defaults derived as `fcuemu sitl` does."""

import json
import os
import subprocess
import sys


def test_the_firmware_alone_runs_with_its_airframe_defaults_and_leaves_no_file_behind(tmp_path):
    """It runs on its defaults, finds no simulator and says so; it leaves no file or folder behind."""
    p = subprocess.run([sys.executable, "-m", "fcuemu.tools.cli", "fcu", "--airframe", "seed003", "--instance", "39",
                        "--hil", "udpout:127.0.0.1:9", "--no-api-link", "--no-gcs-link", "--hil-connect-timeout", "0.5",
                        "--state-dir", "none"],
                       capture_output=True, text=True, timeout=60, env=dict(os.environ, TMPDIR=str(tmp_path)),
                       cwd=tmp_path)
    events = [json.loads(line[len("@fcuemu "):]) for line in p.stdout.splitlines() if line.startswith("@fcuemu ")]
    assert events[0]["event"] == "ready" and events[0]["sysid"] == 40
    assert "no simulator answered on udpout:127.0.0.1:9" in p.stderr  # nobody there: it says so and stops
    assert p.returncode == 3 and events[-1]["event"] == "summary" and events[-1]["rc"] == 3
    assert not list(tmp_path.glob("fcuemu-defaults-*"))  # the defaults it wrote for itself are gone
    assert not (tmp_path / "none").exists()  # `--state-dir none`: no state folder, as for `fcuemu sitl`
