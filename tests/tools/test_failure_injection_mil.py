"""MAV_CMD_INJECT_FAILURE in MIL (the fcu's own decision, the sim's models): refusals, detection from the
data, the health bits, the reactions, and determinism with failures."""

import pytest
from pymavlink.dialects.v20 import common as m

from fcuemu.fcu.commander import health
from fcuemu.tools.mil import MilVehicle
from fcuemu.tools.scenario import format as scenario_format

ACC, DEN, UNS = m.MAV_RESULT_ACCEPTED, m.MAV_RESULT_DENIED, m.MAV_RESULT_UNSUPPORTED


def hovering(seed=2, **params):
    v = MilVehicle(seed=seed, params={"SYS_FAILURE_EN": 1, "MIS_TAKEOFF_ALT": 3.0, **params})
    v.run_to(1_000_000)
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACC and v.command(m.MAV_CMD_NAV_TAKEOFF) == ACC
    v.run_to(6_000_000)
    return v


def texts(v, since_us=0):
    return [e.text for e in v.events if e.time_us >= since_us]


def test_refusals_with_reasons():
    v = MilVehicle(seed=1)
    v.run_to(200_000)
    assert v.inject_failure("gps", "off") == DEN  # SYS_FAILURE_EN = 0, PX4's default
    assert "SYS_FAILURE_EN" in texts(v)[-1]
    v.set_param("SYS_FAILURE_EN", 1)
    assert v.command(m.MAV_CMD_INJECT_FAILURE, 99, 1, 0) == DEN and "unknown failure unit 99" in texts(v)[-1]
    assert v.command(m.MAV_CMD_INJECT_FAILURE, 4, 42, 0) == DEN and "unknown failure type 42" in texts(v)[-1]
    assert v.inject_failure("motor", "off", 7) == DEN and "no motor instance 7" in texts(v)[-1]
    assert v.inject_failure("baro", "off", 2) == DEN
    assert v.inject_failure("airspeed", "off") == UNS and "not supported" in texts(v)[-1]
    assert v.inject_failure("gps", "slow") == UNS
    assert v.inject_failure("mavlink_signal", "off") == UNS  # MIL has no ground links
    assert v.plant.failures == {}
    assert v.inject_failure("gps", "off") == ACC and v.plant.failures == {"gps": "off"}
    assert v.inject_failure("gps", "ok") == ACC and v.plant.failures == {}


@pytest.mark.parametrize("unit, ftype, bit, text", [
    ("mag", "stuck", health.MAG, "Mag #0 fail: STALE!"),
    ("baro", "garbage", health.BARO, "Baro #0 fail: ERR DNST!"),
    ("battery", "off", health.BATTERY, "Battery #1 fail: TIMEOUT!"),
])
def test_warning_failures_are_detected_and_flight_goes_on(unit, ftype, bit, text):
    v = hovering()
    assert v.fw.bus.vehicle_status.health & bit
    assert v.inject_failure(unit, ftype) == ACC
    v.run_to(13_000_000)
    vs = v.fw.bus.vehicle_status
    assert any(t.startswith(text) for t in texts(v, 6_000_000)), texts(v, 6_000_000)
    assert not vs.health & bit and vs.armed and vs.mode_name == "AUTO.LOITER" and vs.failsafe is None
    assert abs(v.plant.x[2] + 3.0) < 1.0 and abs(v.plant.x[0]) < 1.0


def test_imu_failure_terminates_in_the_air():
    v = hovering()
    assert v.inject_failure("accel", "garbage") == ACC
    v.run_to(6_500_000)
    vs = v.fw.bus.vehicle_status
    assert vs.terminated and not vs.armed and not vs.health & health.ACCEL
    assert any(t.startswith("Accel #0 fail: ERR DNST!") for t in texts(v))


def test_motor_failure_is_detected_and_terminates_when_the_breaker_allows():
    v = hovering(CBRK_FLIGHTTERM=0)
    assert v.inject_failure("motor", "off", 1) == ACC
    v.run_to(8_000_000)
    assert v.fw.bus.vehicle_status.terminated
    assert any(t.startswith("Critical failure detected: terminate flight") for t in texts(v))
    v = hovering()  # PX4's default CBRK_FLIGHTTERM: detected and said, not terminated
    v.inject_failure("motor", "off", 1)
    v.run_to(8_000_000)
    assert not v.fw.bus.vehicle_status.terminated
    assert any("flight termination disabled by CBRK_FLIGHTTERM" in t for t in texts(v))


def test_gps_loss_lands_and_battery_cell_failure_triggers_the_battery_failsafe():
    v = hovering()
    v.inject_failure("gps", "off")
    v.run_to(9_000_000)
    assert v.fw.bus.vehicle_status.mode_name == "AUTO.LAND"
    v = hovering()
    v.inject_failure("battery", "wrong")
    v.run_to(8_000_000)
    vs = v.fw.bus.vehicle_status
    assert vs.mode_name == "AUTO.LAND" and "battery" in vs.failsafe


def test_same_seed_and_failure_time_same_flight():
    def flight():
        v = hovering(seed=5)
        v.inject_failure("gyro", "garbage")  # garbage values come from a seeded stream
        v.run_to(7_000_000)
        return v.sim_rows, v.fcu_rows
    assert flight() == flight()


@pytest.mark.parametrize("fields, message", [
    ({"unit": "gsp", "type": "off"}, "events[0].unit: unknown unit 'gsp' (did you mean 'gps'?)"),
    ({"unit": "gps", "typ": "off"}, "events[0].typ: unknown key"),
    ({"unit": "gps"}, "events[0].type: missing"),
    ({"unit": "gps", "type": "off", "instance": -1}, "events[0].instance: must be an integer in [0, 255]"),
    ({"name": "gps_lsot"}, "events[0].name: unknown name 'gps_lsot' (did you mean 'gps_lost'?)"),
    ({"name": "gps_lost", "unit": "gps"}, "events[0].unit: not a field of this fault"),
    ({"value": 0.5}, "events[0]: a fault needs name"),
])
def test_scenario_fault_typos_name_the_field(fields, message):
    raw = {"name": "x", "duration_s": 5.0, "events": [{"t": 1.0, "action": "fault", **fields}]}
    with pytest.raises(scenario_format.ScenarioError) as e:
        scenario_format.parse(raw, "f.toml")
    assert message in str(e.value) and str(e.value).startswith("f.toml: ") and "\n" not in str(e.value)


def test_a_scenario_fault_enables_failure_injection():
    sc = scenario_format.parse({"name": "x", "events": [{"t": 1.0, "action": "fault", "unit": "mag",
                                                         "type": "off"}]})
    assert sc.all_params()["SYS_FAILURE_EN"] == 1
