"""CP_*: collision prevention in position mode (PX4's names, defaults and ranges; lib/collision_prevention/
collisionprevention_params.c)."""

from ..registry import INT32, REAL32, define

G = "Multicopter Position Control"

define("CP_DIST", REAL32, -1.0, -1.0, 15.0, "m",
       "Minimum distance the vehicle should keep to all obstacles (negative: collision prevention off)", G)
define("CP_DELAY", REAL32, 0.4, 0.0, 1.0, "s", "Average delay of the range sensor message plus the tracking delay", G)
define("CP_GUIDE_ANG", REAL32, 30.0, 0.0, 90.0, "deg",
       "Angle left/right from the commanded setpoint by which the setpoint may be turned towards more free space", G)
define("CP_GO_NO_DATA", INT32, 0, 0, 1, "", "Allow moving in directions without sensor data", G,
       values=((0, "Disabled"), (1, "Enabled")))
