"""Several vehicles side by side (fixed instances and 'auto') do not interfere."""

from fcuemu.tools.vehicle import SimVehicle, m


def _takeoff(v, alt):
    v.run_for(1.0)
    v.set_param("MIS_TAKEOFF_ALT", float(alt))
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_ACCEPTED
    assert v.command(m.MAV_CMD_NAV_TAKEOFF) == m.MAV_RESULT_ACCEPTED


def _fly_pair(a, b):
    _takeoff(a, 3.0)
    _takeoff(b, 6.0)
    a.run_for(10.0)
    b.run_for(10.0)
    return a.estimate()["alt_m"], b.estimate()["alt_m"]


def test_two_auto_instances_fly_independently():
    with SimVehicle(seed=1) as a, SimVehicle(seed=2) as b:
        assert a.running.instance != b.running.instance
        assert a.sysid != b.sysid
        alt_a, alt_b = _fly_pair(a, b)
        assert abs(alt_a - 3.0) < 0.3 and abs(alt_b - 6.0) < 0.3


def test_fixed_instances_use_their_ports_and_sysids():
    with SimVehicle(seed=1, instance="40") as a, SimVehicle(seed=2, instance="41") as b:
        assert (a.sysid, b.sysid) == (41, 42)
        assert a.running.sim_ready["port"] == 4600 and b.running.sim_ready["port"] == 4601
        alt_a, alt_b = _fly_pair(a, b)
        assert abs(alt_a - 3.0) < 0.3 and abs(alt_b - 6.0) < 0.3
