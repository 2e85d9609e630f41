"""Stopping a process: SIGTERM ends it cleanly with its summary, however many SIGTERMs come (a launcher
that dies takes its children with PR_SET_PDEATHSIG, and whoever cleans up may signal them again)."""

import json
import os
import select
import signal
import socket
import subprocess
import sys
import time

import pytest


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(argv):
    p = subprocess.Popen([sys.executable, "-m", "fcuemu.tools.child", *argv], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 30.0
    line = b""
    while b'"ready"' not in line:
        assert time.monotonic() < deadline and p.poll() is None, p.stderr.read().decode(errors="replace")
        if select.select([p.stdout], [], [], 1.0)[0]:
            line = p.stdout.readline()
    return p


@pytest.mark.parametrize("program", ["fcu", "sim"])
def test_a_burst_of_sigterms_still_ends_with_the_summary_and_no_traceback(program):
    hil = _free_udp_port()
    argv = (["fcu", "--instance", "0", "--hil", f"udpout:127.0.0.1:{hil}", "--no-api-link", "--no-gcs-link",
             "--hil-connect-timeout", "60"] if program == "fcu"
            else ["sim", "--hil", f"udp:127.0.0.1:{hil}", "--connect-timeout", "60"])
    p = _start(argv)
    try:
        for _ in range(300):  # one SIGTERM, then more while it writes its summary
            if p.poll() is not None:
                break
            os.kill(p.pid, signal.SIGTERM)
            time.sleep(0.0005)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    assert p.returncode == 0, err.decode(errors="replace")
    assert b"Traceback" not in err, err.decode(errors="replace")
    events = [json.loads(x[len(b"@fcuemu "):]) for x in out.splitlines() if x.startswith(b"@fcuemu ")]
    assert any(e.get("event") == "summary" for e in events), out[-2000:]
