"""Commander parameters: arming, land detection, failsafes (PX4 names, PX4 defaults unless noted)."""

from ..registry import INT32, REAL32, define

define("COM_DISARM_LAND", REAL32, 2.0, -1.0, 20.0, "s", "Disarm this long after landing (-1: never)")
define("COM_DISARM_PRFLT", REAL32, 10.0, -1.0, 20.0, "s", "Disarm this long after arming without takeoff (-1: never)")
define("COM_DL_LOSS_T", REAL32, 10.0, 5.0, 300.0, "s", "GCS data link loss time-out (vehicle time)")
define("COM_OF_LOSS_T", REAL32, 1.0, 0.0, 60.0, "s", "Offboard setpoint loss time-out (vehicle time)")
define("COM_OBL_RC_ACT", INT32, 0, 0, 7, "", "Action on offboard loss",
       values=((0, "Position (Hold without sticks)"), (1, "Altitude"), (2, "Manual"), (3, "Return"),
               (4, "Land"), (5, "Hold"), (6, "Terminate"), (7, "Disarm")))
define("COM_RC_LOSS_T", REAL32, 0.5, 0.0, 35.0, "s", "Manual control (MANUAL_CONTROL) loss time-out")
define("COM_ARM_WO_GPS", INT32, 1, 0, 1, "", "Allow arming without a global position (modes that need none)")
define("COM_LOW_BAT_ACT", INT32, 3, 0, 3, "", "Battery failsafe action (PX4 default 0 = warning only)",
       values=((0, "Warning"), (2, "Land at critical level"), (3, "Return at critical, land at emergency level")))
define("COM_POS_FS_DELAY", REAL32, 1.0, 0.0, 100.0, "s", "Delay before a position-loss failsafe acts")
define("COM_FAST_START", INT32, 1, 0, 1, "",
       "fcuemu: 1 = armable as soon as the estimator converges; 0 = realistic PX4-like start (COM_START_T)")
define("COM_START_T", REAL32, 5.0, 0.0, 60.0, "s", "fcuemu: with COM_FAST_START 0, minimum time before arming")
define("LNDMC_Z_VEL_MAX", REAL32, 0.5, 0.1, 10.0, "m/s", "Land detector: max climb/descent rate")
define("LNDMC_XY_VEL_MAX", REAL32, 1.5, 0.1, 10.0, "m/s", "Land detector: max horizontal velocity")
define("LNDMC_ROT_MAX", REAL32, 20.0, 1.0, 180.0, "deg/s", "Land detector: max rotation rate")
define("LNDMC_TRIG_TIME", REAL32, 1.0, 0.1, 10.0, "s", "Land detector: time the conditions must hold")
define("MAV_SYS_ID", INT32, 1, 1, 250, "", "MAVLink system id (set by --instance / --sysid)")
define("COM_POSCTL_NAVL", INT32, 0, 0, 1, "", "Position control navigation loss response (POSCTL without position)",
       values=((0, "Altitude / Manual"), (1, "Land / Descend")))
define("COM_LKDOWN_TKO", REAL32, 3.0, -1.0, 5.0, "s",
       "Timeout after takeoff in which an attitude failure locks the motors down")
define("CBRK_FLIGHTTERM", INT32, 121212, 0, 121212, "",
       "Circuit breaker for flight termination by the failure detector (121212: disabled, PX4's default)")
define("SYS_FAILURE_EN", INT32, 0, 0, 1, "", "Enable failure injection (MAV_CMD_INJECT_FAILURE)",
       values=((0, "Disabled"), (1, "Enabled")))
define("FD_FAIL_R", INT32, 60, 60, 180, "deg", "Failure detector: maximum roll before an attitude failure")
define("FD_FAIL_P", INT32, 60, 60, 180, "deg", "Failure detector: maximum pitch before an attitude failure")
define("FD_FAIL_R_TTRI", REAL32, 0.3, 0.02, 5.0, "s", "Failure detector: roll failure trigger time")
define("FD_FAIL_P_TTRI", REAL32, 0.3, 0.02, 5.0, "s", "Failure detector: pitch failure trigger time")
