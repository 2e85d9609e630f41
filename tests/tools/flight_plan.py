"""One flight for the snapshot tests, on any scenario driver (MIL or PIL): a mission in progress
with a motor fault before the snapshot times, and a GPS loss after them."""

from fcuemu.tools.scenario.format import parse
from fcuemu.tools.scenario.runner import ScenarioRunner

SCENARIO = parse({"name": "snapshot-flight", "duration_s": 12.0, "seed": 4, "events": [
    {"t": 0.5, "action": "mission", "items": [
        {"cmd": "takeoff", "alt_m": 4.0},
        {"cmd": "waypoint", "ned_m": [6.0, 0.0, -4.0]},
        {"cmd": "waypoint", "ned_m": [6.0, 6.0, -5.0], "hold_s": 1.0},
        {"cmd": "rtl"}]},
    {"t": 1.0, "action": "arm"},
    {"t": 1.0, "action": "mission_start"},
    {"t": 2.5, "action": "fault", "name": "motor2_efficiency", "value": 0.85},
    {"t": 10.0, "action": "fault", "name": "gps_lost", "value": 1.0},
]})
END_US = SCENARIO.duration_us
SNAPSHOT_TIMES_US = (3_000_000, 5_504_000, 8_000_000)  # after the motor fault, before the GPS loss
LATE_FAULT_US = 10_000_000


def fly_to(driver, t_us: int, done: set) -> None:
    """Apply the scenario's events up to vehicle time t_us (each once: `done` holds those applied)."""
    runner = ScenarioRunner(SCENARIO, driver)
    for i, ev in enumerate(SCENARIO.events):
        if ev.t_us > t_us:
            break
        if i in done:
            continue
        driver.run_to(ev.t_us)
        runner._apply(ev)
        done.add(i)
    driver.run_to(t_us)


def after_restore(t_us: int) -> set:
    """The events a vehicle restored at t_us has had."""
    return {i for i, ev in enumerate(SCENARIO.events) if ev.t_us <= t_us}
