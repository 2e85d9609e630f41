"""Failsafes flown in MIL (the firmware core and the plant in-process, exactly as in the processes)."""

import pytest
from pymavlink.dialects.v20 import common as m

from fcuemu.tools.mil import MilVehicle

T_PERIOD = 4000


def _airborne(**kw):
    v = MilVehicle("luukkonen", seed=3, **kw)
    v.run_to(1_000_000)
    v.set_param("MIS_TAKEOFF_ALT", 5.0)
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_ACCEPTED
    assert v.command(m.MAV_CMD_NAV_TAKEOFF) == m.MAV_RESULT_ACCEPTED
    v.run_to(10_000_000)
    assert v.fw.commander.mode.name == "AUTO.LOITER" and not v.fw.commander.landed
    return v


def _run_until(v, cond, limit_us):
    while not cond() and v.time_us < limit_us:
        v.run_to(v.time_us + 25 * T_PERIOD)
    return cond()


def test_low_battery_returns_at_critical_and_lands_at_emergency():
    # A tiny pack for the firmware's coulomb counter: it drains in well under a minute of hover.
    v = _airborne(params={"BAT_CAPACITY": 40.0})
    assert _run_until(v, lambda: v.fw.commander.mode.name == "AUTO.RTL", 120_000_000)
    assert v.fw.commander.failsafe == "critical battery"
    assert v.fw.bus.battery.remaining < v.params["BAT_CRIT_THR"]
    assert _run_until(v, lambda: v.fw.commander.mode.name == "AUTO.LAND", 200_000_000)
    assert v.fw.commander.failsafe == "emergency battery"
    assert _run_until(v, lambda: not v.fw.commander.armed, 300_000_000)
    texts = [e.text for e in v.events]
    assert any("Critical battery" in t for t in texts) and any("Emergency battery" in t for t in texts)


def test_gps_loss_in_flight_lands_the_vehicle():
    v = _airborne()
    v.set_fault("gps_lost", True)
    assert _run_until(v, lambda: v.fw.commander.mode.name == "AUTO.LAND", 20_000_000)
    assert v.fw.commander.failsafe == "position estimate lost"
    assert _run_until(v, lambda: not v.fw.commander.armed, 80_000_000)
    assert v.plant.on_ground


def test_user_takes_back_control_only_by_command_after_a_failsafe():
    v = _airborne(params={"BAT_CAPACITY": 600.0})
    assert _run_until(v, lambda: v.fw.commander.mode.name == "AUTO.RTL", 400_000_000)
    v.run_to(v.time_us + 500_000)
    assert v.fw.commander.mode.name == "AUTO.RTL"  # stays in the failsafe mode by itself
    assert v.command(m.MAV_CMD_DO_SET_MODE, 1, 4, 3) == m.MAV_RESULT_ACCEPTED  # the user picks Hold
    assert v.fw.commander.mode.name == "AUTO.LOITER" and v.fw.commander.failsafe is None


def test_arming_is_refused_with_a_reason_while_the_estimator_converges():
    v = MilVehicle("luukkonen", seed=1)
    v.run_to(8_000)  # two samples: nothing converged yet
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_TEMPORARILY_REJECTED
    assert v.fw.commander.check_failures
    v.run_to(1_000_000)
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_ACCEPTED
