"""MAV_CMD_INJECT_FAILURE over real MAVLink (pymavlink through tools.vehicle.SimVehicle): the gate, the
refusals, a sensor failure relayed to the sim and seen in SYS_STATUS, a link failure on the fcu."""

import pytest
from pymavlink import mavutil

from fcuemu.tools.vehicle import SimVehicle, VehicleError

m = mavutil.mavlink


def test_failure_injection_over_mavlink():
    with SimVehicle(seed=3) as v:
        v.run_for(1.0)
        assert v.inject_failure("baro", "off") == m.MAV_RESULT_DENIED  # SYS_FAILURE_EN = 0
        v.recv("STATUSTEXT", 5, lambda t: "SYS_FAILURE_EN" in t.text)
        assert v.set_param("SYS_FAILURE_EN", 1).param_value != 0
        assert v.command(m.MAV_CMD_INJECT_FAILURE, 99, 1, 0) == m.MAV_RESULT_DENIED
        assert v.inject_failure("airspeed", "off") == m.MAV_RESULT_UNSUPPORTED
        assert v.inject_failure("motor", "off", 9) == m.MAV_RESULT_DENIED
        baro = m.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
        assert v.request("SYS_STATUS").onboard_control_sensors_health & baro
        assert v.inject_failure("baro", "off") == m.MAV_RESULT_ACCEPTED  # relayed to the sim, its ack
        v.run_for(1.0)
        assert not v.request("SYS_STATUS").onboard_control_sensors_health & baro
        assert any(t.startswith("Baro #0 fail: TIMEOUT!") for _, _, t in v.texts())
        assert v.inject_failure("baro", "ok") == m.MAV_RESULT_ACCEPTED
        v.run_for(1.0)
        assert v.request("SYS_STATUS").onboard_control_sensors_health & baro

        own = v.link_index(v._link_name) + 1  # the link this client talks on (1-based instance)
        assert v.inject_failure("mavlink_signal", "off", own) == m.MAV_RESULT_ACCEPTED
        v.run_for(0.5)  # time control still crosses the dead link
        with pytest.raises(VehicleError):
            v.request("HEARTBEAT", timeout_s=1.5)
        assert v.inject_failure("mavlink_signal", "ok", own) == m.MAV_RESULT_ACCEPTED
        assert v.request("HEARTBEAT").autopilot == m.MAV_AUTOPILOT_PX4
