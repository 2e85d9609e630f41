"""FLW_TGT_*: the follow-target mode (PX4's AutoFollowTarget parameters: names, types, defaults, ranges).

MAVSDK's follow_me plugin reads FLW_TGT_HT, FLW_TGT_DST, FLW_TGT_FA, FLW_TGT_RS and FLW_TGT_MAX_VEL
as floats and FLW_TGT_ALT_M as an integer when it starts, and writes them from `set_config`.
Where PX4 sets no upper bound, the maximum here is float32's largest value.
"""

from ..registry import INT32, REAL32, define

G = "Follow target"
_NO_MAX = 3.4028234663852886e38

define("FLW_TGT_HT", REAL32, 8.0, 8.0, _NO_MAX, "m", "Follow target: height above the target (or home)", G)
define("FLW_TGT_DST", REAL32, 8.0, 1.0, _NO_MAX, "m", "Follow target: horizontal distance to keep from the target", G)
define("FLW_TGT_FA", REAL32, 180.0, -180.0, 180.0, "deg",
       "Follow target: angle to follow from, relative to the target's course (0 in front, 90 right, 180 behind)", G)
define("FLW_TGT_ALT_M", INT32, 0, 0, 2, "", "Follow target: altitude mode", G,
       values=((0, "2D tracking: constant height above home"), (1, "2D + terrain: constant height above the ground"),
               (2, "3D tracking: track the target's altitude")))
define("FLW_TGT_MAX_VEL", REAL32, 5.0, 0.0, 20.0, "m/s",
       "Follow target: maximum tangential speed when the follow angle around the target changes", G)
define("FLW_TGT_RS", REAL32, 0.1, 0.0, 1.0, "",
       "Follow target: responsiveness of the target estimator (lower follows the target's position faster, "
       "filters less noise)", G)
