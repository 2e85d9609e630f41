"""MAV_CMD_DO_ORBIT flown in MIL: the whole firmware and the plant, through the fcu's own command handler."""

import math

from pymavlink.dialects.v20 import common as m

from fcuemu.iolib.wire import PX4_MODES, custom_mode
from fcuemu.tools.mil import MilVehicle

T_PERIOD = 4000


def _airborne():
    v = MilVehicle("luukkonen", seed=5, log=False)
    v.run_to(1_000_000)
    v.set_param("MIS_TAKEOFF_ALT", 10.0)
    assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_ACCEPTED
    assert v.command(m.MAV_CMD_NAV_TAKEOFF) == m.MAV_RESULT_ACCEPTED
    v.run_to(14_000_000)
    assert v.fw.commander.mode.name == "AUTO.LOITER"
    return v


def _distance_and_angle(v, center):
    p = v.fw.bus.estimate.pos_ned_m
    return math.hypot(p[0] - center[0], p[1] - center[1]), math.atan2(p[1] - center[1], p[0] - center[0])


def test_orbit_command_flies_the_circle_and_a_mode_command_leaves_it():
    v = _airborne()
    e = v.fw.bus.estimate
    lat, lon, _ = v.fw.frame.to_global(e, (e.pos_ned_m[0] + 15.0, e.pos_ned_m[1], 0.0))
    home_alt = v.fw.bus.home.alt_amsl_m
    # COMMAND_INT as MAVSDK sends it: centre in degE7, altitude AMSL (whatever the frame says).
    r = v.command(m.MAV_CMD_DO_ORBIT, 12.0, 3.0, 0.0, math.nan, int(round(lat * 1e7)), int(round(lon * 1e7)),
                  home_alt + 12.0, int_frame=m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
    assert r == m.MAV_RESULT_ACCEPTED
    vs = v.fw.bus.vehicle_status
    assert vs.custom_mode == custom_mode(*PX4_MODES["POSCTL.ORBIT"]) and not vs.auto
    center = v.fw.commander.mode.center
    v.run_to(v.time_us + 20_000_000)
    d0, a0 = _distance_and_angle(v, center)
    assert abs(d0 - 12.0) < 1.0, d0
    dists, t0 = [], v.time_us
    while v.time_us < t0 + 10_000_000:
        v.run_to(v.time_us + 100 * T_PERIOD)
        dists.append(_distance_and_angle(v, center)[0])
    d1, a1 = _distance_and_angle(v, center)
    turned = (a1 - a0) % (2 * math.pi)
    # 3 m/s on 12 m is 0.25 rad/s, clockwise; the velocity loop trails a turning setpoint (drag, the
    # D term on the measured centripetal acceleration) by a few tenths of a m/s, as PX4's does.
    assert 2.0 < turned < 2.6, turned
    assert max(abs(d - 12.0) for d in dists) < 1.0
    alt = v.fw.bus.estimate.ref_alt_amsl_m - v.fw.bus.estimate.pos_ned_m[2]
    assert abs(alt - (home_alt + 12.0)) < 0.5
    # Facing the centre (yaw behaviour 0).
    p = v.fw.bus.estimate.pos_ned_m
    to_center = math.atan2(center[1] - p[1], center[0] - p[0])
    assert abs(math.remainder(v.fw.bus.estimate.yaw_rad - to_center, 2 * math.pi)) < 0.15
    # Out of limits: refused, the running orbit unchanged.
    assert v.command(m.MAV_CMD_DO_ORBIT, 5000.0) == m.MAV_RESULT_DENIED
    assert v.fw.commander.mode.radius == 12.0
    from fcuemu.fcu.modes.orbit import OrbitRequest

    assert v.fw.commander.orbit(v.time_us, OrbitRequest(-0.5)).reason == "Orbit radius limit exceeded"
    # A mode command leaves the orbit: Hold stops there.
    assert v.command(m.MAV_CMD_DO_SET_MODE, 1, 4, 3) == m.MAV_RESULT_ACCEPTED
    assert v.fw.commander.mode.name == "AUTO.LOITER"
    v.run_to(v.time_us + 5_000_000)
    assert math.hypot(*v.fw.bus.estimate.vel_ned_m_s[:2]) < 0.3


def test_orbit_is_refused_on_the_ground():
    v = MilVehicle("luukkonen", seed=5, log=False)
    v.run_to(1_000_000)
    assert v.command(m.MAV_CMD_DO_ORBIT, 10.0) == m.MAV_RESULT_TEMPORARILY_REJECTED
    assert v.fw.commander.mode.name == "AUTO.LOITER"
