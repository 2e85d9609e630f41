"""The estimator on the plant's own sensors, vehicle resting on the ground, checked against truth.

Model-in-the-loop without the link: the readings are converted field by field as the fcu's HIL
decoder does (float32 on the wire is not modelled here).
"""

import dataclasses
import math

import pytest

from fcuemu.fcu.estimator import Estimator, EstimatorConfig, MapProjection
from fcuemu.fcu.topics import GpsSample, SensorSample

plant_mod = pytest.importorskip("fcuemu.sim.plant")
airframe_mod = pytest.importorskip("fcuemu.sim.airframe")


def euler(q):
    w, x, y, z = q
    return (math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
            math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x)))),
            math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


@pytest.mark.parametrize("seed,yaw_deg", [(0, 0.0), (1, 130.0), (2, -75.0)])
def test_converges_on_the_resting_plant(seed, yaw_deg):
    cfg = plant_mod.PlantConfig(seed=seed, initial_yaw_rad=math.radians(yaw_deg))
    plant = plant_mod.Plant(airframe_mod.load_airframe("luukkonen"), cfg)
    field = cfg.mag_field_ned_gauss
    est = Estimator(dataclasses.replace(EstimatorConfig.default(),
                                        mag_decl_rad=math.atan2(field[1], field[0])))
    converged_s = None
    mag_sum = [0.0, 0.0, 0.0]
    for _ in range(250 * 4):
        g = plant.sample_gps()
        if g is not None:
            est.update_gps(GpsSample(g.time_us, g.fix_type, g.lat_deg, g.lon_deg, g.alt_amsl_m, g.eph_m,
                                     g.epv_m, g.vel_ned_m_s, g.satellites))
        s = plant.sample_sensors()
        mag_sum = [a + b for a, b in zip(mag_sum, s.mag_frd_gauss)]
        e = est.update_imu(SensorSample(s.time_us, s.accel_frd_m_s2, s.gyro_frd_rad_s, s.mag_frd_gauss,
                                        s.abs_pressure_hpa, s.pressure_alt_m, s.temperature_c,
                                        s.fields_updated))
        if converged_s is None and est.status.converged:
            converged_s = s.time_us * 1e-6
        if converged_s is not None:
            assert est.status.converged, est.status.reason  # and stays so
        plant.step(4000)
    assert converged_s is not None and converged_s <= 1.0, est.status.reason
    tr = plant.truth()
    roll, pitch, yaw = euler(tr.q_wxyz)
    assert abs(math.degrees(e.roll_rad - roll)) < 0.5 and abs(math.degrees(e.pitch_rad - pitch)) < 0.5
    # the heading the magnetometer itself gives (hard-iron offset included) at the true attitude
    w, x, y, z = tr.q_wxyz
    mx, my, mz = mag_sum
    north = (1 - 2 * (y * y + z * z)) * mx + 2 * (x * y - w * z) * my + 2 * (x * z + w * y) * mz
    east = 2 * (x * y + w * z) * mx + (1 - 2 * (x * x + z * z)) * my + 2 * (y * z - w * x) * mz
    mag_yaw_err = math.atan2(field[1], field[0]) - math.atan2(east, north)
    dyaw = (e.yaw_rad - yaw - mag_yaw_err + math.pi) % (2 * math.pi) - math.pi
    assert abs(math.degrees(dyaw)) < 0.7
    assert abs(math.degrees(mag_yaw_err)) < 5.0
    n, east = MapProjection(e.ref_lat_deg, e.ref_lon_deg).project(tr.lat_deg, tr.lon_deg)
    assert math.hypot(e.pos_ned_m[0] - n, e.pos_ned_m[1] - east) < 1.5  # GPS noise of the origin fix
    assert abs((e.ref_alt_amsl_m - e.pos_ned_m[2]) - tr.alt_amsl_m) < 2.5   # GPS vertical offset
    assert math.hypot(*e.vel_ned_m_s) < 0.1
