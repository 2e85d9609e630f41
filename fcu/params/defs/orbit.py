"""MC_ORBIT_*: the orbit mode (PX4's Orbit flight task parameters: names, types, defaults, ranges)."""

from ..registry import INT32, REAL32, define

G = "Flight Task Orbit"

define("MC_ORBIT_RAD_MAX", REAL32, 1000.0, 1.0, 10000.0, "m",
       "Orbit: largest radius MAV_CMD_DO_ORBIT may ask for (a larger one is refused)", G)
define("MC_ORBIT_YAW_MOD", INT32, 0, 0, 4, "", "Orbit: yaw behaviour when DO_ORBIT asks for 'unchanged' (5)", G,
       values=((0, "Front to circle center"), (1, "Hold initial heading"), (2, "Uncontrolled"),
               (3, "Hold front tangent to circle"), (4, "Manually (yaw stick) controlled")))
