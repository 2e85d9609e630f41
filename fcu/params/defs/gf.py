"""GF_*: the geofence (PX4's names, defaults and ranges; navigator/geofence_params.c)."""

from ..registry import INT32, REAL32, define

G = "Geofence"

define("GF_ACTION", INT32, 2, 0, 5, "", "Geofence violation action", G,
       values=((0, "None"), (1, "Warning"), (2, "Hold mode"), (3, "Return mode"), (4, "Terminate"), (5, "Land mode")))
define("GF_SOURCE", INT32, 0, 0, 1, "", "Geofence position source", G, values=((0, "GPOS"), (1, "GPS")))
define("GF_MAX_HOR_DIST", REAL32, 0.0, 0.0, 10000.0, "m", "Max horizontal distance from home (0: disabled)", G)
define("GF_MAX_VER_DIST", REAL32, 0.0, 0.0, 10000.0, "m", "Max vertical distance above home (0: disabled)", G)
define("GF_PREDICT", INT32, 0, 0, 1, "", "Pre-emptive geofence triggering (the braking point is checked)", G,
       values=((0, "Disabled"), (1, "Enabled")))
