"""Navigator and flight-mode parameters (PX4 names, PX4 defaults unless noted)."""

from ..registry import INT32, REAL32, define

define("MIS_TAKEOFF_ALT", REAL32, 2.5, 0.0, 1000.0, "m", "Takeoff altitude above home (MAV_CMD_NAV_TAKEOFF without altitude)")
define("NAV_ACC_RAD", REAL32, 2.0, 0.05, 200.0, "m",
       "Default acceptance radius of a waypoint (PX4 default 10 m for all vehicles; 2 m suits a multicopter)")
define("RTL_RETURN_ALT", REAL32, 30.0, 0.0, 150.0, "m",
       "Return mode: altitude above the destination to fly back at (PX4 default 60 m)")
define("RTL_TYPE", INT32, 0, 0, 3, "", "Return mode destination (direct path in every case)",
       values=((0, "Closest of home and rally points"), (1, "Closest rally point or mission landing, else home"),
               (2, "Mission landing, else home"), (3, "Closest of home, mission landing and rally points")))
define("MPC_XY_CRUISE", REAL32, 5.0, 0.5, 20.0, "m/s", "Horizontal cruise speed in auto modes")
define("MPC_Z_V_AUTO_UP", REAL32, 3.0, 0.5, 8.0, "m/s", "Climb speed in auto modes")
define("MPC_Z_V_AUTO_DN", REAL32, 1.5, 0.5, 4.0, "m/s", "Descent speed in auto modes")
define("MPC_TKO_SPEED", REAL32, 1.5, 0.5, 5.0, "m/s", "Takeoff climb speed")
define("MPC_LAND_SPEED", REAL32, 0.7, 0.3, 3.0, "m/s", "Landing descent speed")
define("MPC_ACC_HOR", REAL32, 3.0, 1.0, 15.0, "m/s^2", "Horizontal acceleration of auto-mode trajectories")
define("MPC_VEL_MANUAL", REAL32, 10.0, 1.0, 20.0, "m/s", "POSCTL: horizontal speed at full stick")
define("MPC_MAN_TILT_MAX", REAL32, 35.0, 1.0, 85.0, "deg", "ALTCTL/STABILIZED: tilt at full stick")
define("MPC_MAN_Y_MAX", REAL32, 150.0, 0.0, 400.0, "deg/s", "Manual modes: yaw rate at full stick")
define("NAV_DLL_ACT", INT32, 0, 0, 6, "", "Action on GCS data link loss (COM_DL_LOSS_T)",
       values=((0, "Disabled"), (1, "Hold"), (2, "Return"), (3, "Land"), (5, "Terminate"), (6, "Disarm")))
define("NAV_RCL_ACT", INT32, 2, 1, 6, "", "Action on manual control loss in a manual mode (COM_RC_LOSS_T)",
       values=((1, "Hold"), (2, "Return"), (3, "Land"), (5, "Terminate"), (6, "Disarm")))
define("MPC_YAWRAUTO_MAX", REAL32, 45.0, 0.0, 360.0, "deg/s", "Maximum yaw rate in auto modes (orbit heading changes)")
