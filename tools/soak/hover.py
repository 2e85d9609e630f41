"""A lockstep vehicle hovering at 5 m, and how well it holds there while something is done to it.

`Hover(**spec)` starts a vehicle (tools.vehicle.SimVehicle, step logs on), arms, takes off and
settles as fast as the machine allows, then `window(fn)` lets it run at real-time speed while
`fn()` runs, and measures over that stretch of vehicle time, from the sim's own step log: the
largest altitude error from the 5 m hold and the largest horizontal drift from where the stretch
began. `finish()` stops it and returns the fcu's summary (task overruns and runs, link counters).
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile

from pymavlink.dialects.v20 import common as m

from fcuemu.iolib.steplog import read as read_steplog

from ..vehicle import SimVehicle

ALT_M = 5.0


class Hover:
    def __init__(self, seed: int = 1, settle_s: float = 6.0, **spec):
        self.log_dir = tempfile.mkdtemp(prefix="fcuemu-soak-")
        spec.setdefault("peer_timeout_s", 5.0)
        self.v = SimVehicle(seed=seed, log_dir=self.log_dir, speed=0.0, **spec)
        self.v.start()
        self.windows: list = []
        try:
            self.v.run_for(1.0)
            self.v.set_param("MIS_TAKEOFF_ALT", ALT_M)
            if self.v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) != m.MAV_RESULT_ACCEPTED:
                raise RuntimeError("the vehicle refused to arm")
            if self.v.command(m.MAV_CMD_NAV_TAKEOFF) != m.MAV_RESULT_ACCEPTED:
                raise RuntimeError("the vehicle refused to take off")
            self.v.run_for(settle_s)
        except BaseException:
            self.close()
            raise

    @property
    def running(self):
        return self.v.running

    def port(self, link: str) -> int:
        return self.v.running.link_port(link)

    def window(self, fn, speed: float = 1.0):
        """Run `fn()` while the vehicle flies at `speed`; the stretch of vehicle time is kept for `errors`."""
        t0 = self.v.time_us
        self.v.set_speed(speed)
        self.v.resume()
        try:
            result = fn()
        finally:
            self.v.check_alive()
            self.v.pause()
        self.windows.append((t0, self.v.time_us))
        return result

    def alive(self) -> bool:
        return self.v.group.poll_failure() is None

    def answers(self, timeout_s: float = 10.0) -> bool:
        """The vehicle still answers a command (a REQUEST_MESSAGE) after what was done to it."""
        result = self.v.command(m.MAV_CMD_REQUEST_MESSAGE, m.MAVLINK_MSG_ID_AUTOPILOT_VERSION, timeout_s=timeout_s)
        return result == m.MAV_RESULT_ACCEPTED

    def finish(self) -> dict:
        """Stop the vehicle; (fcu summary, sim summary, [per window (alt error m, drift m, vehicle s)])."""
        self.v.stop(grace_s=10.0)  # time for the summaries (link counters) on a loaded machine
        for c in self.v.group.children.values():
            c.proc.wait()
        import time

        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and any(c.summary is None for c in self.v.group.children.values()
                                                  if c.name in ("sim", "fcu")):
            time.sleep(0.02)  # the reader threads take the summary lines
        fcu = self.v.group.children["fcu"].summary or {}
        sim = self.v.group.children["sim"].summary or {}
        errors = self.errors()
        self.close()
        return {"fcu": fcu, "sim": sim, "windows": errors}

    def errors(self) -> list:
        log = read_steplog(os.path.join(self.log_dir, "sim_states.bin"))
        t, x, y, z = log["t_us"], log["x"], log["y"], log["z"]
        out = []
        for t0, t1 in self.windows:
            w = (t >= t0) & (t <= t1)
            if not w.any():
                out.append({"alt_error_m": math.nan, "drift_m": math.nan, "vehicle_s": 0.0})
                continue
            i0 = int(w.argmax())
            alt_err = float(abs(-z[w] - ALT_M).max())
            drift = float(((x[w] - x[i0]) ** 2 + (y[w] - y[i0]) ** 2).max() ** 0.5)
            out.append({"alt_error_m": alt_err, "drift_m": drift, "vehicle_s": (t1 - t0) / 1e6})
        return out

    def close(self) -> None:
        self.v.stop()
        shutil.rmtree(self.log_dir, ignore_errors=True)


def overruns(fcu_summary: dict) -> dict:
    """Task overruns of an fcu summary: total, task runs, and the worst task time."""
    tasks = fcu_summary.get("tasks") or {}
    return {"overruns": sum(t.get("overruns", 0) for t in tasks.values()),
            "runs": sum(t.get("runs", 0) for t in tasks.values()),
            "max_task_us": max((t.get("max_us", 0.0) for t in tasks.values()), default=0.0)}
