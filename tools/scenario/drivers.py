"""The two ways to fly a scenario: MIL (firmware core + plant in-process) and PIL (the processes).

Both expose the same small interface the runner uses: run_to, start_from, command, command_int,
set_param, offboard_local, upload_mission, set_wind, set_fault, logs, texts. Inputs are
quantized as MAVLink carries them in both (float32 parameters and setpoints, integer
mission coordinates), so MIL sees exactly what PIL's firmware receives.
"""

from __future__ import annotations

import os
import shutil
import tempfile

from pymavlink.dialects.v20 import common as mavlink

from fcuemu.fcu.mavlink.offboard import OffboardHandler
from fcuemu.fcu.mission.store import MissionItem
from fcuemu.iolib.steplog import read as read_steplog
from fcuemu.iolib.wire import FAULTS

from ..mil import MilVehicle, Wire
from ..vehicle import SimVehicle, VehicleError, attitude_target_args, local_ned_target_args
from ..vehicle_spec import VehicleSpec
from .format import Scenario


class MilDriver:
    def __init__(self, sc: Scenario, params: dict | None = None, quantize: bool = True):
        p = sc.all_params()
        p.update(params or {})
        self.v = MilVehicle(sc.airframe, seed=sc.seed, params=p, home=sc.home, noise=sc.noise,
                            wind_ned_m_s=sc.wind_ned_m_s, gust_std_m_s=sc.gust_std_m_s, quantize=quantize,
                            motor_model=sc.motor_model, initial=sc.initial_state(), world=sc.world())
        self.q = self.v.q
        self._offboard_handler = OffboardHandler(self.v.fw, lambda severity, text: None)
        self._pos_target = Wire(mavlink.MAVLink_set_position_target_local_ned_message, quantize)
        self._att_target = Wire(mavlink.MAVLink_set_attitude_target_message, quantize)

    def _q3(self, v):
        q = self.q
        return tuple(q(x) for x in v)

    def run_to(self, t_us: int) -> None:
        self.v.run_to(t_us)

    def start_from(self, path: str) -> int:
        """Restore a snapshot; its vehicle time (us)."""
        return self.v.restore(path)

    def command(self, cmd: int, *params) -> int:
        return self.v.command(cmd, *params)

    def command_int(self, cmd: int, frame: int, p1, p2, p3, p4, x: int, y: int, z: float) -> int:
        return self.v.command(cmd, p1, p2, p3, p4, x, y, z, int_frame=frame)

    def set_param(self, name: str, value) -> None:
        d = self.v.params.defs[name]
        self.v.set_param(name, int(value) if d.type == "INT32" else self.q(float(value)))

    def _offboard(self, wire, args) -> None:
        """A setpoint message through the fcu's own offboard handler, fields as the wire has them."""
        msg = wire(*args)
        msg.get_type = lambda: wire.msgname
        self._offboard_handler.handle(None, msg)

    def offboard_local(self, pos, vel, yaw) -> None:
        self._offboard(self._pos_target, local_ned_target_args(self.v.fw.time_us // 1000, 1, pos, vel, yaw))

    def offboard_attitude(self, roll, pitch, yaw, thrust) -> None:
        self._offboard(self._att_target, attitude_target_args(self.v.fw.time_us // 1000, 1, roll, pitch, yaw, thrust))

    def obstacle_distance(self):
        """OBSTACLE_DISTANCE as the vehicle would answer a REQUEST_MESSAGE now (None: no range data)."""
        from types import SimpleNamespace

        from fcuemu.fcu.mavlink.streams import obstacle_distance

        return obstacle_distance.build(SimpleNamespace(bus=self.v.fw.bus))

    def upload_mission(self, items) -> None:
        q = self.q
        self.v.fw.mission.replace(
            MissionItem(seq, frame, cmd, q(p1), q(p2), q(p3), q(p4), x, y, q(z))
            for seq, frame, cmd, p1, p2, p3, p4, x, y, z in items)

    def set_wind(self, wind_ned_m_s, gust_std_m_s: float) -> None:
        self.v.set_wind(self._q3(wind_ned_m_s), self.q(gust_std_m_s))

    def set_fault(self, name: str, value: float) -> None:
        self.v.set_fault(name, self.q(value) if name.endswith("efficiency") else value >= 0.5)

    def logs(self):
        return self.v.arrays()

    def texts(self) -> list:
        return [(e.time_us / 1e6, e.severity, e.text) for e in self.v.events]


class PilDriver:
    """The scenario over MAVLink against the fcu and sim processes (UDP or the serial pty link)."""

    def __init__(self, sc: Scenario, *, link: str = "udp", speed: float = 0.0, log_dir: str | None = None,
                 params: dict | None = None, peer_timeout_s: float = 5.0, spec: VehicleSpec | None = None):
        """`spec` (optional) supplies the vehicle settings the scenario does not own (instance,
        links to clients, baud); the scenario's airframe, seed, home, noise, wind and parameters win."""
        p = sc.all_params()
        p.update(params or {})
        # Without a log directory of the caller's, the step logs live in a scratch directory
        # that goes once they have been read (logs()).
        self._scratch = log_dir is None
        self.log_dir = log_dir or tempfile.mkdtemp(prefix=f"fcuemu-pil-{sc.name}-")
        spec = spec or VehicleSpec(instance="auto", speed=speed, link=link, peer_timeout_s=peer_timeout_s,
                                   api_link=False, gcs_link=False)
        spec.airframe, spec.seed, spec.home, spec.noise = sc.airframe, sc.seed, sc.home, sc.noise
        spec.wind_ned_m_s, spec.gust_std_m_s, spec.log_dir = sc.wind_ned_m_s, sc.gust_std_m_s, self.log_dir
        spec.motor_model = sc.motor_model
        spec.world = sc.world_doc() or spec.world  # the scenario's world, else the vehicle's own (sitl --world)
        spec.init_pos_ned_m, spec.init_vel_ned_m_s = sc.initial_pos_ned_m, sc.initial_vel_ned_m_s
        spec.init_attitude_deg, spec.init_rates_deg_s = sc.initial_attitude_deg, sc.initial_rates_deg_s
        spec.param_set = {**spec.param_set, **p}
        self.v = SimVehicle(spec, start_paused=True)
        self.v.start()
        self._texts = []
        self._stopped = False

    def run_to(self, t_us: int) -> None:
        self.v.run_to(t_us)

    def start_from(self, path: str) -> int:
        """Restore a snapshot; its vehicle time (us)."""
        return int(round(self.v.restore(path) * 1e6))

    def command(self, cmd: int, *params) -> int:
        return self.v.command(cmd, *params)

    def command_int(self, cmd: int, frame: int, p1, p2, p3, p4, x: int, y: int, z: float) -> int:
        return self.v.command_int(cmd, frame, p1, p2, p3, p4, x, y, z)

    def set_param(self, name: str, value) -> None:
        echo = self.v.set_param(name, value)
        if echo is None:
            raise VehicleError(f"no echo for {name}")

    def offboard_local(self, pos, vel, yaw) -> None:
        self.v.offboard_local(pos, vel, yaw)

    def offboard_attitude(self, roll, pitch, yaw, thrust) -> None:
        self.v.offboard_attitude(roll, pitch, yaw, thrust)

    def obstacle_distance(self):
        """The vehicle's OBSTACLE_DISTANCE now (REQUEST_MESSAGE); None when it has no range data."""
        try:
            return self.v.request("OBSTACLE_DISTANCE", timeout_s=2.0)
        except VehicleError:
            return None

    def upload_mission(self, items) -> None:
        self.v.upload_mission(items)

    def set_wind(self, wind_ned_m_s, gust_std_m_s: float) -> None:
        self.v.set_wind(wind_ned_m_s, gust_std_m_s)

    def set_fault(self, name: str, value: float) -> None:
        self.v.set_fault(FAULTS[name], value)

    def stop(self) -> None:
        if not self._stopped:
            self._stopped = True
            self._texts = self.v.texts()
            self.v.stop()

    def logs(self):
        self.stop()
        try:
            return (read_steplog(os.path.join(self.log_dir, "sim_states.bin")),
                    read_steplog(os.path.join(self.log_dir, "fcu_steps.bin")))
        finally:
            if self._scratch:
                shutil.rmtree(self.log_dir, ignore_errors=True)

    def texts(self) -> list:
        return self._texts

    def summaries(self) -> dict:
        return {name: c.summary for name, c in self.v.group.children.items()}


