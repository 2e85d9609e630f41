"""State estimator parameters (fcu/estimator): PX4's EKF2_* names where PX4 has one, ATT_* for the
attitude filter (PX4's former attitude_estimator_q). Defaults are PX4's unless the description says
why not. `fcu.estimator.EstimatorConfig.from_params` is the only reader."""

from fcuemu.fcu.params import INT32, REAL32, define

# -- attitude filter (complementary, Mahony-style) ------------------------------------------------
define("ATT_W_ACC", REAL32, 0.2, 0.0, 1.0, "1/s",
       "Complementary filter weight of the accelerometer (tilt correction gain, rad/s per rad).")
define("ATT_W_MAG", REAL32, 0.1, 0.0, 1.0, "1/s",
       "Complementary filter weight of the magnetometer (yaw-only correction gain, rad/s per rad).")
define("ATT_W_GYRO_BIAS", REAL32, 0.1, 0.0, 1.0, "1/s",
       "Gyro bias learning weight: the bias integrates the weighted corrections times this.")
define("ATT_BIAS_MAX", REAL32, 0.05, 0.0, 2.0, "rad/s", "Largest gyro bias the filter may learn, per axis.")
define("ATT_MAG_DECL", REAL32, 0.0, -180.0, 180.0, "deg",
       "Magnetic declination: heading of the horizontal field, east of true north.")
define("ATT_ACC_COMP", INT32, 1, 0, 1, "",
       "Remove the GPS-measured linear acceleration from the accelerometer before the tilt correction.",
       values=((0, "Disabled"), (1, "Enabled")))

# -- position / velocity filter -------------------------------------------------------------------
define("EKF2_ACC_NOISE", REAL32, 0.35, 0.01, 1.0, "m/s^2",
       "Accelerometer noise for the velocity prediction (white, at PX4's 10 ms filter period).")
define("EKF2_ACC_B_NOISE", REAL32, 0.003, 0.0, 0.01, "m/s^3",
       "Process noise of the accelerometer bias states (random walk; they also absorb tilt error x g).")
define("EKF2_GPS_P_NOISE", REAL32, 0.5, 0.01, 10.0, "m",
       "GPS position noise floor: the reported eph/epv are used when larger.")
define("EKF2_GPS_V_NOISE", REAL32, 0.3, 0.01, 5.0, "m/s", "GPS velocity measurement noise.")
define("EKF2_BARO_NOISE", REAL32, 3.5, 0.01, 15.0, "m",
       "Barometric altitude noise (per fused sample; baro samples are averaged to 25 Hz).")
define("EKF2_GPS_P_GATE", REAL32, 5.0, 1.0, 20.0, "SD", "GPS position innovation gate.")
define("EKF2_GPS_V_GATE", REAL32, 5.0, 1.0, 20.0, "SD", "GPS velocity innovation gate.")
define("EKF2_BARO_GATE", REAL32, 5.0, 1.0, 20.0, "SD", "Barometric altitude innovation gate.")

# -- GPS quality checks and timing ----------------------------------------------------------------
define("EKF2_GPS_CHECK", INT32, 13, 0, 1023, "",
       "GPS checks before use (PX4's bits): 0 satellite count (EKF2_REQ_NSATS), 2 horizontal accuracy"
       " (EKF2_REQ_EPH), 3 vertical accuracy (EKF2_REQ_EPV). PX4's other bits (PDOP, speed accuracy,"
       " drift) need data HIL_GPS lacks: accepted, ignored. Default 13 = the implemented three.")
define("EKF2_REQ_EPH", REAL32, 3.0, 2.0, 100.0, "m", "Largest GPS horizontal accuracy (eph) accepted.")
define("EKF2_REQ_EPV", REAL32, 5.0, 2.0, 100.0, "m", "Largest GPS vertical accuracy (epv) accepted.")
define("EKF2_REQ_NSATS", INT32, 6, 4, 12, "", "Fewest satellites accepted.")
define("EKF2_REQ_GPS_H", REAL32, 0.5, 0.0, 300.0, "s",
       "GPS checks must pass this long before GPS is first used (origin set, position valid)."
       " PX4 uses 10 s; 0.5 s keeps the emulator armable within 1 s; raise it for a realistic start.")
define("EKF2_NOAID_TOUT", INT32, 1000000, 500000, 10000000, "us",
       "Inertial dead reckoning after the last GPS fusion before position is declared invalid"
       " (PX4: 5 s; 1 s here: a quadcopter's IMU-only position degrades fast).")
