"""The vehicle's services beyond flying: flight logs, log download, FTP, the shell, sensor calibration.

Built by the VehicleInterface; contributes message handlers to its table and three shell
tasks to the schedule (fcu/tasks.py):

- `calibration`: a calibration in progress (calibration.py);
- `ulog`: the ULog flight log (fcu/logger/), only with a state folder;
- `transfers`: what the services stream (LOG_ENTRY / LOG_DATA, FTP burst packets and
  deferred replies, shell output), paced per link and per tick so a download never holds up
  the control loop: on an emulated radio link as much as keeps its buffer half free, on a
  serial link its telemetry budget per tick, on UDP `UDP_BYTES_PER_TICK`.
"""

from __future__ import annotations

import time

from fcuemu.iolib.wire import DISTURB_POSE, SIM_DISTURB_CMD

from ..logger.logger import Logger
from .calibration import CalibrationService
from .dialect import mavlink as m
from .ftp import FtpServer
from .logs import LogServer
from .shell import ShellServer
from .shell_commands import ShellEnv
from .telemetry import FLIGHT_SW_VERSION

UDP_BYTES_PER_TICK = 4096  # ~1 MB/s of vehicle time per link
IDLE_CHECK_TICKS = 250
NAN = float("nan")


def _version_text() -> str:
    v = FLIGHT_SW_VERSION
    return f"{v >> 24 & 0xFF}.{v >> 16 & 0xFF}.{v >> 8 & 0xFF}"


class Services:
    def __init__(self, v, state=None):
        self.v = v
        fw = v.fw
        self.state = state
        self.logger = None
        if state is not None:
            info = {"sys_name": "fcuemu", "ver_hw": "FCUEMU_SITL", "ver_sw": f"fcuemu-{_version_text()}",
                    "ver_sw_release": FLIGHT_SW_VERSION, "sys_os_name": "Linux", "sys_toolchain": "CPython",
                    "sys_uuid": f"fcuemu{v.sysid:04d}", "sys_airframe": v.airframe or "custom"}
            self.logger = Logger(fw.bus, fw.params, fw.frame, state.log_dir, sysid=v.sysid, info=info,
                                 utc_us=lambda t_us: v.telemetry.utc_us() - (fw.time_us - t_us))
        self.logs = LogServer(state.log_dir if state else None,
                              current_log=lambda: self.logger.current_path if self.logger else None)
        self.ftp = FtpServer(state.rootfs if state else None, fw.params,
                             protected=(state.params_file,) if state else ())
        self.calibration = CalibrationService(fw, pose=self._pose if v._forward_to_sim is not None else None)
        if self.logger is not None:
            self.logger.calibrating = lambda: self.calibration.running
        self.shell = ShellServer(ShellEnv(fw, v.sysid, v.airframe, _version_text(), scheduler=lambda: v.sched,
                                          context=self.logger.ctx if self.logger else _context(fw, v.sysid)))
        self._ticks = 0
        # The vehicle's STATUSTEXTs go into the log as well ('L' messages).
        if self.logger is not None:
            send = v.telemetry.statustext

            def statustext(severity: int, text: str) -> None:
                send(severity, text)
                self.logger.on_text(severity, text, fw.time_us)
            v.telemetry.statustext = statustext

    # -- what the VehicleInterface registers ------------------------------------------------------
    def handlers(self) -> dict:
        out = {}
        for server in (self.logs, self.ftp, self.shell):
            for name in server.MESSAGES:
                out[name] = server.handle
        return out

    def tasks(self) -> dict:
        out = {"calibration": self.calibration.task, "transfers": self.task_transfers}
        if self.logger is not None:
            out["ulog"] = self.logger.task
        return out

    # -- the transfers task --------------------------------------------------------------------------
    def task_transfers(self, t_us: int) -> None:
        self._ticks += 1
        if self._ticks % IDLE_CHECK_TICKS == 0:
            self._expire_idle()
        if not (self.logs.active or self.ftp.active or self.shell.active):
            return
        for ls in self.v.links:
            ep = ls.ep
            room = self._room(ls)
            if room <= 0:
                continue
            used = self.logs.pump(ep, room)
            used += self.ftp.pump(ep, room - used)
            used += self.shell.pump(ep, room - used)
            if used:
                ep.flush()

    @staticmethod
    def _room(ls) -> int:
        bulk = getattr(ls.ep.transport, "bulk_room", None)
        if bulk is not None:  # an emulated radio: never fill its buffer
            return bulk()
        if ls.datarate:  # a serial line: its budget per tick
            return int(ls.datarate / 250)
        return UDP_BYTES_PER_TICK

    def _expire_idle(self) -> None:
        now = time.monotonic()
        for ep, s in list(self.ftp.sessions.items()):
            if not s.burst and now - s.last_use > 10.0:
                s.close()
                del self.ftp.sessions[ep]

    # -- the simulator holds the vehicle for a calibration ---------------------------------------------
    def _pose(self, roll_deg, pitch_deg=NAN, yaw_deg=NAN) -> None:
        r = NAN if roll_deg is None else float(roll_deg)
        self.v._forward_to_sim(m.MAVLink_command_long_message(0, 0, SIM_DISTURB_CMD, 0, DISTURB_POSE, r,
                                                              float(pitch_deg), float(yaw_deg), NAN, NAN, NAN))

    def close(self) -> None:
        if self.logger is not None:
            self.logger.stop()
        self.logs.close()
        self.ftp.close()


def _context(fw, sysid):
    from ..logger.topics import Context

    return Context(frame=fw.frame, sysid=sysid)
