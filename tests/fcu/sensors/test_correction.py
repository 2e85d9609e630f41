"""The calibration parameters are applied to every sample the estimator sees (sensor_combined)."""

import math

import pytest

from fcuemu.fcu.params import ParamRegistry
from fcuemu.fcu.sensors.correction import SensorCorrection, board_rotation
from fcuemu.fcu.topics import SensorSample
from fcuemu.tools.mil import MilVehicle

RAW = SensorSample(4000, (0.3, -0.2, -9.7), (0.01, -0.02, 0.03), (0.21, 0.01, 0.43), 1013.0, 5.0, 20.0, 0x1FF)


def test_default_parameters_pass_the_sample_itself():
    assert SensorCorrection(ParamRegistry()).apply(RAW) is RAW


def test_offsets_scales_and_board_rotation():
    p = ParamRegistry()
    p.set_many({"CAL_ACC0_XOFF": 0.1, "CAL_ACC0_XSCALE": 1.1, "CAL_GYRO0_ZOFF": 0.03, "CAL_MAG0_XOFF": 0.01,
                "CAL_MAG0_YSCALE": 2.0})
    s = SensorCorrection(p).apply(RAW)
    assert s.accel_frd_m_s2[0] == pytest.approx((0.3 - 0.1) * 1.1, rel=1e-6)
    assert s.gyro_frd_rad_s[2] == pytest.approx(0.0, abs=1e-7) and s.gyro_frd_rad_s[0] == RAW.gyro_frd_rad_s[0]
    assert s.mag_frd_gauss[:2] == pytest.approx((0.20, 0.02), rel=1e-6)
    # A board mounted pitched up 10 deg reads, on a level airframe, what a pitched-up vehicle reads;
    # SENS_BOARD_Y_OFF = 10 turns that back into level.
    g, th = 9.80665, math.radians(10.0)
    tilted = SensorSample(0, (g * math.sin(th), 0.0, -g * math.cos(th)), (0.0, 0.0, 0.0), (0.2, 0.0, 0.4), 1013.0,
                          0.0, 20.0, 0x7)
    q = ParamRegistry()
    q.set("SENS_BOARD_Y_OFF", 10.0)
    ax, ay, az = SensorCorrection(q).apply(tilted).accel_frd_m_s2
    assert (ax, ay, az) == pytest.approx((0.0, 0.0, -g), abs=1e-5)
    assert board_rotation(0.0, 0.0, 0.0) == ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def test_the_firmware_estimates_on_the_calibrated_sample():
    v = MilVehicle("luukkonen", seed=1, log=False, params={"CAL_GYRO0_XOFF": 0.05})
    v.run_to(200_000)
    raw, used = v.fw.bus.sensor, v.fw.bus.sensor_combined
    assert used is not raw
    assert used.gyro_frd_rad_s[0] == pytest.approx(raw.gyro_frd_rad_s[0] - 0.05, abs=1e-7)
