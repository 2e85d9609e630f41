"""The firmware's schedule: one table of every task, its rate, time budget, and the topics it reads and writes.

Anchor: ArduPilot's scheduler table and PX4's work queues. Tasks run in table order within a
250 Hz tick; a slower task runs on every tick its period divides. `core` tasks are the
firmware itself (fcu/core.py: the same code in the fcu process and in-process MIL runs);
`shell` tasks belong to the fcu process only (fcu/process.py: the HIL answer, telemetry,
link emulation, the step log, calibration, the ULog, transfers). Topics are the slots of `fcu.topics.Bus`; "in" lists what a
task reads from the bus and "out" what it publishes there (tests/fcu/test_tasks.py flies the
firmware with a bus that records every access and holds each core task to its row).

Inputs from the links (sensor, GPS, battery samples, pilot and offboard setpoints, commands)
arrive between ticks; the estimator consumes a GPS or battery sample on the tick of the
sensor sample it came with.
"""

from __future__ import annotations

from dataclasses import dataclass

CONTROL_HZ = 250
SLOW_HZ = 50  # commander, navigator, position control
CORE, SHELL = "core", "shell"


@dataclass(frozen=True, slots=True)
class TaskSpec:
    name: str
    rate_hz: int
    budget_us: int
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    owner: str  # CORE or SHELL
    optional: bool = False  # present only when configured (an emulated link, a log directory)
    doc: str = ""
    debug_inputs: tuple[str, ...] = ()  # read only in a debug configuration (--truth)


TASKS: tuple[TaskSpec, ...] = (
    TaskSpec("estimator", CONTROL_HZ, 60, ("sensor", "vehicle_status"), ("sensor_combined", "estimate", "gps", "battery"),
             CORE, doc="calibration applied to the sample; attitude and position estimate from IMU, mag, baro and GPS; "
                       "the battery's state",
             debug_inputs=("truth",)),
    TaskSpec("estimator_status", SLOW_HZ, 40, (), ("estimator_status",), CORE,
             doc="the estimator's health, for the checks and failsafes"),
    TaskSpec("commander", SLOW_HZ, 200,
             ("estimate", "estimator_status", "sensor", "sensor_times", "gps", "battery", "home", "manual_control",
              "offboard_setpoint", "torque_setpoint", "geofence_status"),
             ("vehicle_status", "home", "geofence_status"), CORE,
             doc="land detector, home, auto-disarm, pre-arm checks and the geofence (5 Hz), failsafes, health"),
    TaskSpec("navigator", SLOW_HZ, 100,
             ("vehicle_status", "estimate", "home", "manual_control", "offboard_setpoint", "follow_target",
              "obstacle_distance"),
             ("trajectory_setpoint", "attitude_setpoint", "control_mode", "vehicle_status", "orbit_status"), CORE,
             doc="the flight mode's setpoint (the orbit mode also publishes its orbit; position mode's collision "
                 "prevention reads the range sensor); a completed mode hands over"),
    TaskSpec("position", SLOW_HZ, 60,
             ("vehicle_status", "control_mode", "trajectory_setpoint", "attitude_setpoint", "estimate",
              "takeoff_status"),
             ("attitude_setpoint", "takeoff_status"), CORE,
             doc="takeoff handling, then position and velocity control -> attitude and thrust"),
    TaskSpec("attitude", CONTROL_HZ, 40,
             ("attitude_setpoint", "estimate", "vehicle_status", "takeoff_status", "control_mode"),
             ("torque_setpoint", "rates_setpoint"), CORE,
             doc="attitude law (ATT_CTRL_MODE) and, for the PX4 cascade, the rate PID -> torque"),
    TaskSpec("mixer", CONTROL_HZ, 30, ("torque_setpoint", "vehicle_status", "takeoff_status"),
             ("actuator_outputs",), CORE,
             doc="control allocation: torque and thrust -> motor commands"),
    TaskSpec("hil_out", CONTROL_HZ, 60, ("actuator_outputs",), (), SHELL,
             doc="HIL_ACTUATOR_CONTROLS to the simulator (lockstep: the sim steps while the rest runs)"),
    TaskSpec("telemetry", CONTROL_HZ, 300,
             ("estimate", "gps", "battery", "home", "vehicle_status", "trajectory_setpoint", "attitude_setpoint",
              "rates_setpoint", "torque_setpoint", "actuator_outputs", "sensor", "sensor_combined", "estimator_status",
              "geofence_status", "orbit_status", "obstacle_distance"), (), SHELL,
             doc="streams at each link's rates, events as STATUSTEXT, mission and parameter protocol timers"),
    TaskSpec("link_emu", CONTROL_HZ, 150, (), (), SHELL, optional=True,
             doc="advances the emulated radio links to vehicle time"),
    TaskSpec("log", CONTROL_HZ, 30,
             ("estimate", "trajectory_setpoint", "attitude_setpoint", "rates_setpoint", "torque_setpoint",
              "actuator_outputs", "vehicle_status"), (), SHELL, optional=True,
             doc="one row of the per-step log (fcu_steps.bin)"),
    TaskSpec("calibration", CONTROL_HZ, 60, ("sensor", "sensor_combined", "estimate", "vehicle_status"), (), SHELL,
             doc="a sensor calibration in progress (MAV_CMD_PREFLIGHT_CALIBRATION): samples, fits, CAL_* parameters"),
    TaskSpec("ulog", CONTROL_HZ, 80,
             ("sensor_combined", "estimate", "actuator_outputs", "vehicle_status", "manual_control", "battery",
              "attitude_setpoint", "rates_setpoint", "trajectory_setpoint", "gps", "home"), (), SHELL, optional=True,
             doc="the ULog flight log in the state folder (fcu/logger/; with --state-dir)"),
    TaskSpec("transfers", CONTROL_HZ, 300, (), (), SHELL,
             doc="log download, FTP burst reads and shell output, paced per link and tick"),
)

BY_NAME = {t.name: t for t in TASKS}


def add_tasks(scheduler, functions: dict, owners=(CORE, SHELL), complete: bool = True) -> None:
    """Add the table's tasks of `owners` to `scheduler`, in table order, with `functions[name]`.

    With `complete`, every non-optional task of those owners needs a function; an optional
    one without a function is left out (without `complete`, any task without one is)."""
    unknown = set(functions) - set(BY_NAME)
    if unknown:
        raise ValueError(f"tasks not in the table: {', '.join(sorted(unknown))}")
    for spec in TASKS:
        if spec.owner not in owners:
            continue
        fn = functions.get(spec.name)
        if fn is None:
            if spec.optional or not complete:
                continue
            raise ValueError(f"task {spec.name}: no function given")
        scheduler.add(spec.name, spec.rate_hz, spec.budget_us, fn)


def table() -> str:
    """The table as text (the fcu README shows it)."""
    rows = [f"{'task':<18}{'Hz':>5}{'budget us':>11}  {'owner':<6} in -> out"]
    for t in TASKS:
        rows.append(f"{t.name:<18}{t.rate_hz:>5}{t.budget_us:>11}  {t.owner:<6} "
                    f"{', '.join(t.inputs) or '-'} -> {', '.join(t.outputs) or '-'}")
    return "\n".join(rows)
