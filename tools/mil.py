"""Model-in-the-loop: the firmware core and the plant in one process, no sockets, no processes.

Exactly the lockstep cycle of the two processes, in the same order, with the same
translation code on both ends: the plant's readings become the wire's field values
with sim.hilwire's functions, the values are quantized as MAVLink carries them
(float fields to float32; the field types come from pymavlink's message
definitions), and fcu.mavlink.hil turns them into the firmware's topics. Commands go
through the fcu's own MAVLink command handlers with float32 parameters. So a MIL run
and a PIL run of the same scenario see bit-identical inputs, and any difference
between them is a difference in how the deployed code runs — which is what PIL checks.

Per cycle k (one 4 ms control period):
  HIL_GPS (if due) -> truth (if due) -> BATTERY_STATUS (if due) -> HIL_SENSOR(t_k) -> scheduler tick
  -> HIL_ACTUATOR_CONTROLS -> plant step to t_{k+1}

Snapshots (`snapshot()`, `restore()`, `reset()`) use the processes' own capture code
(sim/snapshot.py, fcu/snapshot.py) and file format (iolib/snapshot.py): a MIL snapshot
restores into a SimVehicle and the other way round.
"""

from __future__ import annotations

import math
import struct
from types import SimpleNamespace

from pymavlink.dialects.v20 import common as mavlink

from fcuemu.fcu import snapshot as fcu_snapshot
from fcuemu.fcu.core import Firmware
from fcuemu.fcu.mavlink import commands as fcu_commands
from fcuemu.fcu.mavlink import failure as fcu_failure
from fcuemu.fcu.mavlink.hil import battery_from_hil, gps_from_hil, obstacle_from_hil, sensor_from_hil
from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.scheduler import Scheduler
from fcuemu.fcu.tasks import CORE, add_tasks
from fcuemu.fcu.topics import StatusEvent
from fcuemu.iolib import snapshot as snap
from fcuemu.sim import snapshot as sim_snapshot
from fcuemu.sim.airframe import Airframe, load_airframe, with_motor_model
from fcuemu.sim.hilwire import (STATE_LOG_COLUMNS, battery_fields, hil_gps_fields, hil_sensor_fields,
                                obstacle_distance_fields)
from fcuemu.sim.plant import FailureError, Plant, PlantConfig

from .airframes import fcu_defaults
from .vehicle_spec import DEFAULT_HOME

CONTROL_PERIOD_US = 4000
_F32 = struct.Struct("<f")


def f32(x: float) -> float:
    return _F32.unpack(_F32.pack(x))[0]


def _same(x: float) -> float:
    return x


class Wire:
    """What the receiver of a MAVLink message sees: its fields, float ones rounded to float32.

    The field names and types come from pymavlink's message definition; all float fields of
    a message are rounded in one struct round trip. With quantize=False the values pass
    unrounded (to measure what the quantization costs).
    """

    def __init__(self, msg_class, quantize: bool = True):
        self.names = msg_class.fieldnames
        self.msgname = msg_class.msgname
        self.float_idx = [i for i, t in enumerate(msg_class.fieldtypes) if t == "float"]
        self.quantize = quantize
        self._cache = {}

    def __call__(self, *args) -> SimpleNamespace:
        values = list(args)
        if self.quantize and self.float_idx:
            flat, shape = [], []
            for i in self.float_idx:
                v = values[i]
                if isinstance(v, (list, tuple)):
                    shape.append(len(v))
                    flat.extend(v)
                else:
                    shape.append(0)
                    flat.append(v)
            st = self._cache.get(len(flat))
            if st is None:
                st = self._cache[len(flat)] = struct.Struct(f"<{len(flat)}f")
            rounded = st.unpack(st.pack(*flat))
            k = 0
            for i, n in zip(self.float_idx, shape):
                if n:
                    values[i] = list(rounded[k:k + n])
                    k += n
                else:
                    values[i] = rounded[k]
                    k += 1
        return SimpleNamespace(**dict(zip(self.names, values)))


class _Command(SimpleNamespace):
    def get_type(self):
        return self.kind


class MilVehicle:
    """One vehicle, in-process. `run_to(t_us)` advances vehicle time; events apply between cycles."""

    def __init__(self, airframe: str = "luukkonen", *, seed: int = 0, params: dict | None = None,
                 home=DEFAULT_HOME, noise: bool = True, wind_ned_m_s=(0.0, 0.0, 0.0), gust_std_m_s: float = 0.0,
                 physics_dt_us: int = 4000, gps_fix_delay_s: float = 0.0, truth_rate_hz: float = 10.0,
                 battery_rate_hz: float = 10.0, log: bool = True, quantize: bool = True,
                 motor_model: str | None = None, initial: dict | None = None, world=None):
        """`motor_model` overrides the airframe's; `initial`: the state at t = 0 as
        `sim.plant.initial_state_fields(...)` gives it (the sim's --init-* options); `world`: obstacles
        and the range sensor (a sim.world.World, the sim's --world)."""
        af = airframe if isinstance(airframe, Airframe) else load_airframe(airframe)
        af = with_motor_model(af, motor_model)
        cfg = PlantConfig(home_lat_deg=home[0], home_lon_deg=home[1], home_alt_m=home[2], seed=seed, noise=noise,
                          ground=True, wind_ned_m_s=tuple(wind_ned_m_s), gust_std_m_s=gust_std_m_s,
                          physics_dt_us=physics_dt_us, gps_fix_delay_s=gps_fix_delay_s, world=world or None,
                          **(initial or {}))
        self.airframe = af
        self.plant = Plant(af, cfg)
        self.params = ParamRegistry()
        self.params.set_defaults(fcu_defaults(af, cfg))
        for name, value in (params or {}).items():
            self.params.set(name, value)
        self.fw = Firmware(self.params)
        self.sched = Scheduler(1e6 / CONTROL_PERIOD_US, profile=False)  # MIL needs no execution profile
        add_tasks(self.sched, self.fw.tasks(), owners=(CORE,))
        self.truth_every = max(1, int(round(1e6 / truth_rate_hz / CONTROL_PERIOD_US))) if truth_rate_hz > 0 else 0
        self.battery_every = max(1, int(round(1e6 / battery_rate_hz / CONTROL_PERIOD_US)))
        self.q = f32 if quantize else _same
        self._hil_sensor = Wire(mavlink.MAVLink_hil_sensor_message, quantize)
        self._hil_gps = Wire(mavlink.MAVLink_hil_gps_message, quantize)
        self._battery = Wire(mavlink.MAVLink_battery_status_message, quantize)
        self._obstacle = Wire(mavlink.MAVLink_obstacle_distance_message, quantize)
        self.k = 0
        self.events = []  # the firmware's StatusEvents, in order
        self.log = log
        self.sim_rows: list = []
        self.fcu_rows: list = []
        self._start = self.snapshot()

    # -- time ---------------------------------------------------------------------
    @property
    def time_us(self) -> int:
        return self.plant.time_us

    def cycle(self) -> None:
        p, fw = self.plant, self.fw
        g = p.sample_gps()
        if g is not None:
            fw.on_gps(gps_from_hil(self._hil_gps(*hil_gps_fields(g))))
        if self.k % self.battery_every == 0 and (b := p.battery_reading()) is not None:
            fw.on_battery(battery_from_hil(self._battery(*battery_fields(b))))
        if (rr := p.sample_ranges()) is not None:
            fw.on_obstacle_distance(obstacle_from_hil(self._obstacle(
                *obstacle_distance_fields(rr, p.config.world.range_sensor))))
        s = sensor_from_hil(self._hil_sensor(*hil_sensor_fields(p.sample_sensors())))
        fw.on_sensor(s)
        self.sched.run(s.time_us)
        out = fw.bus.actuator_outputs
        if out.armed:
            c = out.controls
            q = self.q
            controls = (q(c[0]), q(c[1]), q(c[2]), q(c[3]))
            p.set_actuators(controls, True)
        else:
            controls = (0.0, 0.0, 0.0, 0.0)
            p.set_actuators(controls, False)
        p.step(CONTROL_PERIOD_US)
        self.k += 1
        if self.log:
            self.sim_rows.append((p.time_us, *p.x, 1.0 if p.on_ground else 0.0, *controls,
                                  1.0 if out.armed else 0.0, 1.0 if p.collision else 0.0, p.clearance_m))
            self.fcu_rows.append(fw.log_row())
        for t_us, severity, text in p.take_world_events():  # the sim's STATUSTEXT, relayed by the fcu
            self.events.append(StatusEvent(t_us, severity, text[:50]))
        if fw.events:
            self.events.extend(fw.take_events())

    def run_to(self, t_us: int) -> None:
        while self.plant.time_us < t_us:
            self.cycle()

    # -- snapshots ----------------------------------------------------------------------------
    def snapshot(self, path: str | None = None) -> bytes:
        """The complete state now, as a snapshot file's bytes (also written to `path` if given)."""
        p = self.plant
        parts = {sim_snapshot.PART: sim_snapshot.capture(p, self.k),
                 fcu_snapshot.PART: fcu_snapshot.capture(self.fw, self.sched)}
        data = snap.pack(sim_snapshot.meta(p), parts)
        if path is not None:
            snap.write(path, sim_snapshot.meta(p), parts)
        return data

    def restore(self, source) -> int:
        """Continue from a snapshot (a file path or snapshot bytes); returns its vehicle time (us).

        Checked before anything changes (SnapshotError: another airframe or format version, a
        truncated or foreign file). The per-step rows are cut back to the snapshot's time."""
        if isinstance(source, (bytes, bytearray)):
            meta, parts = snap.unpack(bytes(source))
        else:
            meta, parts = snap.read(source)
        what = "snapshot" if isinstance(source, (bytes, bytearray)) else source
        sim_snapshot.check(meta, self.plant, what)
        if sim_snapshot.PART not in parts or fcu_snapshot.PART not in parts:
            raise snap.SnapshotError(f"{what}: lacks the sim or the fcu part")
        plant_before = self.plant.__getstate__(), self.k
        self.k = sim_snapshot.restore(parts[sim_snapshot.PART], self.plant, what)
        try:
            fcu_snapshot.restore(parts[fcu_snapshot.PART], self.fw, self.sched, what)
        except snap.SnapshotError:
            self.plant.__setstate__(plant_before[0])
            self.k = plant_before[1]
            raise
        t = self.plant.time_us
        self.sim_rows = [r for r in self.sim_rows if r[0] <= t]
        self.fcu_rows = [r for r in self.fcu_rows if r[0] < t]
        return t

    def reset(self) -> int:
        """Back to the state just after construction."""
        return self.restore(self._start)

    # -- inputs from "outside" (the scenario), through the fcu's own command handlers --------
    def command(self, command: int, *params, int_frame: int | None = None) -> int:
        """Execute a MAV_CMD as COMMAND_LONG (or COMMAND_INT with x/y/z = params 5-7); returns MAV_RESULT."""
        ps = [self.q(float(v)) for v in params] + [math.nan] * (7 - len(params))
        if int_frame is None:
            c = _Command(kind="COMMAND_LONG", command=command, confirmation=0,
                         **{f"param{i + 1}": ps[i] for i in range(7)})
        else:
            c = _Command(kind="COMMAND_INT", command=command, frame=int_frame, param1=ps[0], param2=ps[1],
                         param3=ps[2], param4=ps[3], x=int(params[4]), y=int(params[5]), z=ps[6])
        if command == mavlink.MAV_CMD_INJECT_FAILURE:
            return self._inject_failure(c)
        handler = fcu_commands.HANDLERS.get(command)
        if handler is None:
            return mavlink.MAV_RESULT_UNSUPPORTED
        return handler(self.fw, c, self.fw.time_us).code

    def inject_failure(self, unit, ftype, instance: int = 0) -> int:
        """MAV_CMD_INJECT_FAILURE, as tools.vehicle.SimVehicle.inject_failure (names or numbers)."""
        from .vehicle import failure_numbers

        return self.command(mavlink.MAV_CMD_INJECT_FAILURE, *failure_numbers(unit, ftype), instance)

    def _inject_failure(self, c) -> int:
        """MAV_CMD_INJECT_FAILURE as the fcu process decides it (fcu/mavlink/failure.py), the part the
        simulator applies given to the plant here; no ground links in MIL."""
        d = fcu_failure.decide(self.fw, c, 0)
        code = d.result.code
        if d.sim is not None:
            unit, ftype, instance = d.sim
            try:
                self.plant.set_failure(unit, instance, ftype)
            except FailureError as e:
                code = mavlink.MAV_RESULT_UNSUPPORTED if e.unsupported else mavlink.MAV_RESULT_DENIED
        elif code != mavlink.MAV_RESULT_ACCEPTED and d.result.reason:
            self.fw.event(2 if code == mavlink.MAV_RESULT_DENIED else 4, d.result.reason)
        fcu_failure.announce(self.fw, d, code)
        self.events.extend(self.fw.take_events())  # what the ground would read now
        return code

    def set_param(self, name: str, value) -> None:
        self.params.set(name, value)

    def set_wind(self, wind_ned_m_s, gust_std_m_s: float = 0.0) -> None:
        self.plant.set_wind(tuple(wind_ned_m_s), gust_std_m_s)

    def set_fault(self, name: str, value) -> None:
        self.plant.set_fault(name, value)

    # -- results ------------------------------------------------------------------------
    def arrays(self):
        """(sim_states, fcu_steps): column name -> numpy array, like the PIL step logs."""
        import numpy as np

        sim = np.array(self.sim_rows, dtype=float).reshape(-1, len(STATE_LOG_COLUMNS))
        fcu = np.array(self.fcu_rows, dtype=float).reshape(-1, len(Firmware.LOG_COLUMNS))
        return ({c: sim[:, i] for i, c in enumerate(STATE_LOG_COLUMNS)},
                {c: fcu[:, i] for i, c in enumerate(Firmware.LOG_COLUMNS)})
