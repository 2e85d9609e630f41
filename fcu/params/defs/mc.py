"""MC_*: multicopter attitude and rate control (PX4 names, meanings and defaults).

Gains multiply PX4-normalized quantities: the rate loop outputs a torque setpoint in
PX4's normalized units (see ``fcu/control/mixer.py``), so PX4-typical values apply.
"""

from ..registry import REAL32, define

G = "Multicopter Attitude Control"
R = "Multicopter Rate Control"

# -- attitude (quaternion P) ----------------------------------------------------------------
define("MC_ROLL_P", REAL32, 6.5, 0.0, 12.0, "1/s", "Roll P gain: angular error to rate setpoint", G)
define("MC_PITCH_P", REAL32, 6.5, 0.0, 12.0, "1/s", "Pitch P gain: angular error to rate setpoint", G)
define("MC_YAW_P", REAL32, 2.8, 0.0, 5.0, "1/s", "Yaw P gain: angular error to rate setpoint", G)
define("MC_YAW_WEIGHT", REAL32, 0.4, 0.0, 1.0, "",
       "Yaw weight: how much of the yaw error is corrected while the tilt error is corrected "
       "(0 = tilt first, 1 = full attitude at once)", G)
define("MC_ROLLRATE_MAX", REAL32, 220.0, 0.0, 1800.0, "deg/s", "Max roll rate setpoint", G)
define("MC_PITCHRATE_MAX", REAL32, 220.0, 0.0, 1800.0, "deg/s", "Max pitch rate setpoint", G)
define("MC_YAWRATE_MAX", REAL32, 200.0, 0.0, 1800.0, "deg/s", "Max yaw rate setpoint", G)

# -- rate PID (torque = K*(P*e + I*int(e) - D*d(rate)/dt) + FF*rate_sp) --------------------
define("MC_ROLLRATE_P", REAL32, 0.15, 0.01, 0.5, "", "Roll rate P gain", R)
define("MC_ROLLRATE_I", REAL32, 0.2, 0.0, 5.0, "", "Roll rate I gain", R)
define("MC_ROLLRATE_D", REAL32, 0.003, 0.0, 0.05, "", "Roll rate D gain (on the measured rate)", R)
define("MC_ROLLRATE_FF", REAL32, 0.0, 0.0, 1.0, "", "Roll rate feed-forward", R)
define("MC_ROLLRATE_K", REAL32, 1.0, 0.01, 5.0, "", "Roll rate controller gain (scales P, I, D)", R)
define("MC_PITCHRATE_P", REAL32, 0.15, 0.01, 0.6, "", "Pitch rate P gain", R)
define("MC_PITCHRATE_I", REAL32, 0.2, 0.0, 5.0, "", "Pitch rate I gain", R)
define("MC_PITCHRATE_D", REAL32, 0.003, 0.0, 0.05, "", "Pitch rate D gain (on the measured rate)", R)
define("MC_PITCHRATE_FF", REAL32, 0.0, 0.0, 1.0, "", "Pitch rate feed-forward", R)
define("MC_PITCHRATE_K", REAL32, 1.0, 0.01, 5.0, "", "Pitch rate controller gain (scales P, I, D)", R)
define("MC_YAWRATE_P", REAL32, 0.2, 0.0, 0.6, "", "Yaw rate P gain", R)
define("MC_YAWRATE_I", REAL32, 0.1, 0.0, 5.0, "", "Yaw rate I gain", R)
define("MC_YAWRATE_D", REAL32, 0.0, 0.0, 0.05, "", "Yaw rate D gain (on the measured rate)", R)
define("MC_YAWRATE_FF", REAL32, 0.0, 0.0, 1.0, "", "Yaw rate feed-forward", R)
define("MC_YAWRATE_K", REAL32, 1.0, 0.01, 5.0, "", "Yaw rate controller gain (scales P, I, D)", R)
define("MC_RR_INT_LIM", REAL32, 0.3, 0.0, 1.0, "", "Roll rate integrator limit (normalized torque)", R)
define("MC_PR_INT_LIM", REAL32, 0.3, 0.0, 1.0, "", "Pitch rate integrator limit (normalized torque)", R)
define("MC_YR_INT_LIM", REAL32, 0.3, 0.0, 1.0, "", "Yaw rate integrator limit (normalized torque)", R)
define("IMU_DGYRO_CUTOFF", REAL32, 30.0, 0.0, 1000.0, "Hz",
       "Low-pass cutoff of the angular-acceleration (gyro derivative) used by the rate D term; "
       "0 = unfiltered", "Sensors")
