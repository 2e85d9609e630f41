"""MPC_*: multicopter position control (PX4 names, meanings and defaults).

Only the parameters the position-control core uses are defined here; mode/trajectory
parameters (MPC_XY_CRUISE, MPC_TKO_SPEED, MPC_LAND_SPEED, MPC_JERK_*, ...) belong to the
flight modes and may be appended here by their owner.
"""

from ..registry import REAL32, define

G = "Multicopter Position Control"

define("MPC_XY_P", REAL32, 0.95, 0.0, 2.0, "1/s", "Horizontal position P gain", G)
define("MPC_Z_P", REAL32, 1.0, 0.0, 1.5, "1/s", "Vertical position P gain", G)
define("MPC_XY_VEL_P_ACC", REAL32, 1.8, 1.2, 5.0, "1/s", "Horizontal velocity P gain (to m/s^2)", G)
define("MPC_XY_VEL_I_ACC", REAL32, 0.4, 0.0, 60.0, "1/s^2", "Horizontal velocity I gain", G)
define("MPC_XY_VEL_D_ACC", REAL32, 0.2, 0.0, 2.0, "", "Horizontal velocity D gain (on measured acceleration)", G)
define("MPC_Z_VEL_P_ACC", REAL32, 4.0, 2.0, 15.0, "1/s", "Vertical velocity P gain (to m/s^2)", G)
define("MPC_Z_VEL_I_ACC", REAL32, 2.0, 0.2, 3.0, "1/s^2", "Vertical velocity I gain", G)
define("MPC_Z_VEL_D_ACC", REAL32, 0.0, 0.0, 2.0, "", "Vertical velocity D gain (on measured acceleration)", G)
define("MPC_XY_VEL_MAX", REAL32, 12.0, 0.0, 20.0, "m/s", "Maximum horizontal velocity", G)
define("MPC_Z_VEL_MAX_UP", REAL32, 3.0, 0.5, 8.0, "m/s", "Maximum ascent velocity", G)
define("MPC_Z_VEL_MAX_DN", REAL32, 1.5, 0.5, 4.0, "m/s", "Maximum descent velocity", G)
define("MPC_ACC_HOR_MAX", REAL32, 5.0, 2.0, 15.0, "m/s^2",
       "Maximum horizontal acceleration (limits the velocity controller's output plus feed-forward)", G)
define("MPC_JERK_MAX", REAL32, 8.0, 0.5, 500.0, "m/s^3",
       "Maximum horizontal and vertical jerk in position mode (collision prevention's braking curve)", G)
define("MPC_ACC_UP_MAX", REAL32, 4.0, 1.0, 15.0, "m/s^2", "Maximum upward acceleration", G)
define("MPC_ACC_DOWN_MAX", REAL32, 3.0, 1.0, 15.0, "m/s^2", "Maximum downward acceleration", G)
define("MPC_TILTMAX_AIR", REAL32, 45.0, 20.0, 89.0, "deg", "Maximum tilt angle in air", G)
define("MPC_THR_MIN", REAL32, 0.12, 0.05, 0.5, "", "Minimum collective thrust in flight (normalized)", G)
define("MPC_THR_MAX", REAL32, 1.0, 0.0, 1.0, "", "Maximum collective thrust (normalized)", G)
define("MPC_THR_HOVER", REAL32, 0.5, 0.1, 0.8, "",
       "Hover thrust (normalized collective thrust that balances gravity)", G)
define("MPC_THR_XY_MARG", REAL32, 0.3, 0.0, 0.5, "",
       "Horizontal thrust margin kept when vertical thrust is prioritized", G)
