"""The results directory: `<out>/<run_id>.json` (+ `<run_id>.npz`), each written by rename.

A result file that exists is whole (written to a temporary name in the same directory, fsynced,
then renamed over), so `--resume` can trust it, a crash never leaves half a file, and a retried
task that finishes twice just replaces the file with the same content.
"""

from __future__ import annotations

import json
import os

from fcuemu.iolib.files import atomic_write

FINISHED = ("pass", "fail")
MANIFEST = "campaign.json"
REPORT_FILES = ("report.md", "report.json", "report.png", "junit.xml")


def write_json(path: str, obj) -> None:
    atomic_write(path, (json.dumps(obj, indent=1, allow_nan=True) + "\n").encode())


class Store:
    def __init__(self, out: str):
        self.out = out
        os.makedirs(out, exist_ok=True)

    def result_path(self, run_id: str) -> str:
        return os.path.join(self.out, f"{run_id}.json")

    def steps_path(self, run_id: str) -> str:
        return os.path.join(self.out, f"{run_id}.npz")

    def write(self, result: dict, steps: bytes | None) -> None:
        """Per-step data first, then the result: a result on disk means its steps file is there too."""
        run_id = result["run_id"]
        if steps is not None:
            atomic_write(self.steps_path(run_id), steps)
        else:
            try:
                os.unlink(self.steps_path(run_id))
            except FileNotFoundError:
                pass
        write_json(self.result_path(run_id), result)

    def read(self, run_id: str) -> dict | None:
        try:
            with open(self.result_path(run_id), encoding="utf-8") as f:
                r = json.load(f)
        except (OSError, ValueError):
            return None
        return r if r.get("run_id") == run_id else None

    def finished(self, run_ids) -> dict:
        """run_id -> result, for the runs that finished (pass or fail; an error is run again)."""
        out = {}
        for rid in run_ids:
            r = self.read(rid)
            if r is not None and r.get("status") in FINISHED:
                out[rid] = r
        return out

    def existing(self, run_ids) -> list:
        return [rid for rid in run_ids if os.path.exists(self.result_path(rid))]

    def discard(self, run_ids) -> None:
        for rid in run_ids:
            for p in (self.result_path(rid), self.steps_path(rid)):
                try:
                    os.unlink(p)
                except FileNotFoundError:
                    pass
        for name in REPORT_FILES:
            try:
                os.unlink(os.path.join(self.out, name))
            except FileNotFoundError:
                pass
