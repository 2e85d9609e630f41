"""Sensor calibration (PX4's CAL_* for instance 0 of each sensor, SENS_BOARD_* for the level horizon).

Written by the calibration routines (MAV_CMD_PREFLIGHT_CALIBRATION, fcu/mavlink/calibration.py) and
applied to every sample before the estimator (fcu/sensors/correction.py), as PX4's sensors module
does: accel = (raw - OFF) * SCALE, gyro = raw - OFF, mag = SCALE (raw - OFF) with the off-diagonal
terms, then the board rotation SENS_BOARD_X/Y/Z_OFF (roll, pitch, yaw in degrees). A sensor whose
CAL_*_ID is 0 is uncalibrated (PX4 then refuses to arm; fcuemu flies it uncorrected, as the
simulated sensors come with only a small residual offset).
"""

from ..registry import INT32, REAL32, define

G = "Sensor Calibration"
for _axis in "XYZ":
    define(f"CAL_ACC0_{_axis}OFF", REAL32, 0.0, -20.0, 20.0, "m/s^2", f"Accelerometer 0 {_axis} offset", G)
    define(f"CAL_ACC0_{_axis}SCALE", REAL32, 1.0, 0.5, 1.5, "", f"Accelerometer 0 {_axis} scale", G)
    define(f"CAL_GYRO0_{_axis}OFF", REAL32, 0.0, -1.0, 1.0, "rad/s", f"Gyro 0 {_axis} offset", G)
    define(f"CAL_MAG0_{_axis}OFF", REAL32, 0.0, -2.0, 2.0, "gauss", f"Magnetometer 0 {_axis} offset", G)
    define(f"CAL_MAG0_{_axis}SCALE", REAL32, 1.0, 0.2, 5.0, "", f"Magnetometer 0 {_axis} scale", G)
    define(f"CAL_MAG0_{_axis}ODIAG", REAL32, 0.0, -1.0, 1.0, "", f"Magnetometer 0 {_axis} off-diagonal scale", G)
# PX4 reports the simulated sensors' device ids (DRV_*_DEVTYPE_*SIM on the SITL bus) once calibrated.
define("CAL_ACC0_ID", INT32, 0, 0, 2**31 - 1, "", "Accelerometer 0 device id (0: not calibrated)", G)
define("CAL_GYRO0_ID", INT32, 0, 0, 2**31 - 1, "", "Gyro 0 device id (0: not calibrated)", G)
define("CAL_MAG0_ID", INT32, 0, 0, 2**31 - 1, "", "Magnetometer 0 device id (0: not calibrated)", G)
define("CAL_MAG_SIDES", INT32, 63, 34, 63, "", "Sides the magnetometer calibration asks for (bitmask: 63 = all six)", G)
define("SENS_BOARD_X_OFF", REAL32, 0.0, -45.0, 45.0, "deg", "Board rotation offset, roll (level horizon)", "Sensors")
define("SENS_BOARD_Y_OFF", REAL32, 0.0, -45.0, 45.0, "deg", "Board rotation offset, pitch (level horizon)", "Sensors")
define("SENS_BOARD_Z_OFF", REAL32, 0.0, -45.0, 45.0, "deg", "Board rotation offset, yaw", "Sensors")
