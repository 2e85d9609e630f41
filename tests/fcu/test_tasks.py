"""The task table (fcu/tasks.py) is the truth: each task reads and writes exactly the topics its row names.

A MIL flight (a gyro and a level calibration on the ground, take off, orbit, follow a target,
offboard attitude and its failsafe, the pilot's sticks, a mission, return and land) runs with a
bus that records, per task, every topic read and published, with the shell's tasks (telemetry
with every stream, the step log, calibration, the ULog in a state folder, transfers) beside the
core tasks; every topic a task touches must be in its row, and every topic a row names must have
been touched by the flight.
"""

import math

import pytest

from fcuemu.fcu.mavlink.endpoint import Endpoint
from fcuemu.fcu.mavlink.streams import STREAMS
from fcuemu.fcu.mavlink.vehicle import VehicleInterface
from fcuemu.fcu.mission.store import MissionItem
from fcuemu.fcu.scheduler import Scheduler
from fcuemu.fcu.storage import StateDir
from fcuemu.fcu.tasks import BY_NAME, CORE, SHELL, TASKS, add_tasks, table
from fcuemu.fcu.topics import Bus, ManualControl
from fcuemu.tools.mil import MilVehicle
from fcuemu.tools.vehicle import attitude_target_args
from pymavlink.dialects.v20 import common as mavlink


class RecordingBus(Bus):
    __slots__ = ("_task", "_reads", "_writes")

    def __init__(self):
        object.__setattr__(self, "_task", None)
        object.__setattr__(self, "_reads", {})
        object.__setattr__(self, "_writes", {})
        super().__init__()

    def __getattribute__(self, name):
        if not name.startswith("_"):
            task = object.__getattribute__(self, "_task")
            if task is not None:
                object.__getattribute__(self, "_reads").setdefault(task, set()).add(name)
        return object.__getattribute__(self, name)

    def __setattr__(self, name, value):
        task = object.__getattribute__(self, "_task")
        if task is not None:
            object.__getattribute__(self, "_writes").setdefault(task, set()).add(name)
        object.__setattr__(self, name, value)


def _calibrate(vehicle, t_us, **params):
    p = [float(params.get(f"param{i}", 0)) for i in range(1, 8)]
    cmd = mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_PREFLIGHT_CALIBRATION, 0, *p)
    assert vehicle.services.calibration.command(cmd, t_us).ok


def _recorded_flight(state_dir):
    v = MilVehicle("luukkonen", seed=3, log=False, params={"RTL_RETURN_ALT": 6.0})
    bus = RecordingBus()
    # The same firmware, on the recording bus, with each task marked while it runs.
    from fcuemu.fcu.core import Firmware

    v.fw = Firmware(v.params, bus=bus)
    v.sched = Scheduler(250.0, profile=False)

    def marked(name, fn):
        def run(t_us):
            object.__setattr__(bus, "_task", name)
            try:
                fn(t_us)
            finally:
                object.__setattr__(bus, "_task", None)
        return run

    # The shell's telemetry (every stream on, to a sink) and step log, from the same bus.
    vehicle = VehicleInterface(v.fw, [Endpoint("gcs", _Sink(), 1)], sysid=1, state=StateDir(state_dir).create())
    for ls in vehicle.links:
        ls.interval_us = ls.send_interval_us = {name: 20_000 for name in STREAMS}
        ls.next_us = dict.fromkeys(STREAMS, 0)
    functions = {**v.fw.tasks(), **vehicle.tasks(), "log": lambda t_us: v.fw.log_row()}
    add_tasks(v.sched, {n: marked(n, f) for n, f in functions.items()}, complete=False)
    v.run_to(1_000_000)
    _calibrate(vehicle, v.time_us, param1=1)  # gyro
    v.run_to(3_500_000)
    assert v.params["CAL_GYRO0_ID"] != 0 and not vehicle.services.calibration.running
    _calibrate(vehicle, v.time_us, param5=2)  # level horizon
    v.run_to(4_500_000)
    assert not vehicle.services.calibration.running
    v.run_to(7_500_000)  # the attitude estimate starts over after a calibration: aligned again
    assert v.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
    assert v.command(mavlink.MAV_CMD_NAV_TAKEOFF) == 0
    v.run_to(15_500_000)
    assert v.fw.commander.mode.name == "AUTO.LOITER"
    # An orbit (it publishes what it flies), then following a target's FOLLOW_TARGET reports.
    assert v.command(mavlink.MAV_CMD_DO_ORBIT, 5.0, 2.0) == 0
    v.run_to(v.time_us + 2_000_000)
    assert v.fw.commander.mode.name == "POSCTL.ORBIT"
    for k in range(10):
        e = v.fw.bus.estimate
        lat, lon, alt = v.fw.frame.to_global(e, (e.pos_ned_m[0] + 8.0, e.pos_ned_m[1], 0.0))
        v.fw.put_follow_target(lat, lon, alt, (0.0, 0.0, 0.0))
        v.run_to(v.time_us + 200_000)
        if k == 1:
            assert v.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 4, 8) == 0
    assert v.fw.commander.mode.name == "AUTO.FOLLOW_TARGET"
    # Offboard attitude (the navigator hands the position controller nothing).
    for k in range(30):
        v.fw.put_offboard(_attitude(v))
        v.run_to(v.time_us + 100_000)
        if k == 2:
            assert v.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0) == 0
    assert v.fw.commander.mode.name == "OFFBOARD"
    # The stream stops: the offboard failsafe.
    v.run_to(v.time_us + 3_000_000)
    assert v.fw.commander.failsafe == "offboard setpoints lost"
    # The pilot's sticks (position mode), a mission, then return home, land, disarm.
    for k in range(20):
        v.fw.set_manual(ManualControl(v.fw.time_us, 0.3 if k < 10 else 0.0, 0.0, 0.5, 0.1))
        v.run_to(v.time_us + 100_000)
        if k == 2:
            assert v.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 3, 0) == 0
    assert v.fw.commander.mode.name == "POSCTL"
    # A two-waypoint mission (relative altitudes: the second item is planned in flight, from home).
    e = v.fw.bus.estimate
    items = []
    for seq, (n, east) in enumerate(((5.0, 0.0), (5.0, 5.0))):
        lat, lon, _ = v.fw.frame.to_global(e, (n, east, 0.0))
        items.append(MissionItem(seq, 6, 16, 0.0, 1.0, 0.0, math.nan, int(lat * 1e7), int(lon * 1e7), 6.0))
    v.fw.mission.replace(items)
    assert v.command(mavlink.MAV_CMD_MISSION_START) == 0
    end = v.time_us + 60_000_000
    while v.fw.mission.state != 5 and v.time_us < end:  # MISSION_STATE_COMPLETE
        v.run_to(v.time_us + 500_000)
    assert v.fw.mission.state == 5
    assert v.command(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH) == 0
    end = v.time_us + 120_000_000
    while v.fw.commander.armed and v.time_us < end:
        v.run_to(v.time_us + 1_000_000)
    assert not v.fw.commander.armed
    vehicle.close()
    return bus


def _attitude(v):
    from fcuemu.fcu.mavlink.offboard import attitude_setpoint
    from fcuemu.tools.mil import Wire

    msg = Wire(mavlink.MAVLink_set_attitude_target_message)(
        *attitude_target_args(v.fw.time_us // 1000, 1, 0.0, 0.05, 0.0, math.nan))
    return attitude_setpoint(msg, v.fw.time_us, v.params["MPC_THR_HOVER"])


@pytest.fixture(scope="module")
def state_dir(tmp_path_factory):
    return str(tmp_path_factory.mktemp("state"))


@pytest.fixture(scope="module")
def recorded(state_dir):
    return _recorded_flight(state_dir)


class _Sink:
    datagram = True
    description = "sink"

    def send(self, data):
        pass

    def recv(self):
        return b""

    def fileno(self):
        return -1


@pytest.mark.parametrize("name", [t.name for t in TASKS if t.owner == CORE]
                         + ["telemetry", "log", "calibration", "ulog", "transfers"])
def test_core_task_touches_exactly_its_declared_topics(recorded, name):
    spec = BY_NAME[name]
    reads = recorded._reads.get(name, set())
    writes = recorded._writes.get(name, set())
    declared = set(spec.inputs) | set(spec.debug_inputs)
    assert writes <= set(spec.outputs), f"{name} publishes undeclared {sorted(writes - set(spec.outputs))}"
    assert reads - writes <= declared, f"{name} reads undeclared {sorted(reads - writes - declared)}"
    assert set(spec.outputs) <= writes, f"{name} never published {sorted(set(spec.outputs) - writes)}"
    assert set(spec.inputs) <= reads, f"{name} never read {sorted(set(spec.inputs) - reads)}"


def test_the_table_names_only_bus_topics_and_runs_in_its_order():
    topics = set(Bus.__slots__)
    for t in TASKS:
        assert set(t.inputs) <= topics and set(t.outputs) <= topics, t.name
        assert t.owner in (CORE, SHELL)
    sched = Scheduler(250.0)
    add_tasks(sched, {t.name: (lambda t_us: None) for t in TASKS})
    assert [t.name for t in sched.tasks] == [t.name for t in TASKS]
    assert "estimator" in table() and "hil_out" in table()


def test_missing_task_functions_are_an_error():
    sched = Scheduler(250.0)
    with pytest.raises(ValueError, match="hil_out"):
        add_tasks(sched, {t.name: (lambda t_us: None) for t in TASKS if t.name != "hil_out"})
    with pytest.raises(ValueError, match="not in the table"):
        add_tasks(Scheduler(250.0), {"nonsense": lambda t_us: None})


def test_the_recorded_flight_left_one_ulog_that_pyulog_reads(recorded, state_dir):
    """The ULog of the flight (armed to disarmed) in the state folder: PX4's topics, readable by pyulog."""
    from pyulog import ULog

    from fcuemu.fcu.logger.logger import log_files

    files = log_files(StateDir(state_dir).log_dir)
    assert len(files) == 1
    log = ULog(files[0])
    names = {d.name for d in log.data_list}
    for topic in ("vehicle_attitude", "vehicle_local_position", "vehicle_global_position", "sensor_combined",
                  "actuator_outputs", "vehicle_status", "battery_status", "vehicle_attitude_setpoint"):
        assert topic in names, topic
    pos = log.get_dataset("vehicle_local_position").data
    assert min(pos["z"]) < -4.0  # it flew (NED: up is negative)
    status = log.get_dataset("vehicle_status").data
    assert status["arming_state"][0] == 2 and 17 in set(status["nav_state"])  # armed, AUTO.TAKEOFF
    assert log.initial_parameters["CAL_GYRO0_ID"] != 0
    assert any(m.message == "Takeoff detected" for m in log.logged_messages)
