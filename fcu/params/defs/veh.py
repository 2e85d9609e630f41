"""VEH_*: the firmware's model of the vehicle (not in PX4; the seed attitude laws need it).

Defaults: the `luukkonen` airframe (I = diag(4.856e-3, 4.856e-3, 8.801e-3),
J_r 3.357e-5, k_T 2.98e-6, w_max 880 rad/s for thrust-to-weight 2, as sim/airframes/luukkonen.toml). The launcher sets
them per airframe.
"""

from ..registry import REAL32, define

G = "Vehicle Model"

define("VEH_IXX", REAL32, 4.856e-3, 1e-6, 10.0, "kg m^2", "Moment of inertia about body x", G)
define("VEH_IYY", REAL32, 4.856e-3, 1e-6, 10.0, "kg m^2", "Moment of inertia about body y", G)
define("VEH_IZZ", REAL32, 8.801e-3, 1e-6, 10.0, "kg m^2", "Moment of inertia about body z", G)
define("VEH_JR", REAL32, 3.357e-5, 0.0, 1.0, "kg m^2", "Rotor (+ motor) moment of inertia", G)
define("VEH_W_MAX", REAL32, 880.0, 1.0, 100000.0, "rad/s", "Rotor speed at full command (u = 1)", G)
