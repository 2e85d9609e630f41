"""CA_*: control allocation (PX4 names and meanings), plus the output thrust model.

Rotor n = 0..3 is PX4's motor n+1. Position (PX, PY, PZ) in body FRD metres from the
centre of gravity; CT: thrust in N at full command (thrust_i = CT * u_i^2 with
THR_MDL_FAC = 1); KM: moment ratio in metres (yaw moment = KM * thrust), positive for a
rotor turning counter-clockwise seen from above. The defaults are the `luukkonen`
airframe (+ frame, l = 0.225 m, k_T = 2.98e-6, k_Q = 1.14e-7, w_max 880 rad/s: thrust-to-weight 2);
the launcher sets them per airframe.
"""

from ..registry import INT32, REAL32, define

G = "Geometry"
_L = 0.225
_CT = 2.98e-6 * 880.0 ** 2   # k_T * w_max^2 = 2.3077 N, w_max = VEH_W_MAX
_KM = 1.14e-7 / 2.98e-6

define("CA_AIRFRAME", INT32, 0, 0, 0, "", "Airframe type for control allocation", G,
       values=((0, "Multirotor"),))
define("CA_ROTOR_COUNT", INT32, 4, 1, 4, "", "Number of rotors", G)
# PX4 quad +: motor 1 right (CCW), 2 left (CCW), 3 front (CW), 4 rear (CW)
define("CA_ROTOR0_PX", REAL32, 0.0, -100.0, 100.0, "m", "Position of rotor 0, X (forward)", G)
define("CA_ROTOR0_PY", REAL32, _L, -100.0, 100.0, "m", "Position of rotor 0, Y (right)", G)
define("CA_ROTOR0_PZ", REAL32, 0.0, -100.0, 100.0, "m", "Position of rotor 0, Z (down)", G)
define("CA_ROTOR0_CT", REAL32, _CT, 0.0, 100.0, "N", "Thrust of rotor 0 at full command", G)
define("CA_ROTOR0_KM", REAL32, _KM, -1.0, 1.0, "m", "Moment ratio of rotor 0 (yaw moment / thrust), + for CCW", G)
define("CA_ROTOR1_PX", REAL32, 0.0, -100.0, 100.0, "m", "Position of rotor 1, X (forward)", G)
define("CA_ROTOR1_PY", REAL32, -_L, -100.0, 100.0, "m", "Position of rotor 1, Y (right)", G)
define("CA_ROTOR1_PZ", REAL32, 0.0, -100.0, 100.0, "m", "Position of rotor 1, Z (down)", G)
define("CA_ROTOR1_CT", REAL32, _CT, 0.0, 100.0, "N", "Thrust of rotor 1 at full command", G)
define("CA_ROTOR1_KM", REAL32, _KM, -1.0, 1.0, "m", "Moment ratio of rotor 1 (yaw moment / thrust), + for CCW", G)
define("CA_ROTOR2_PX", REAL32, _L, -100.0, 100.0, "m", "Position of rotor 2, X (forward)", G)
define("CA_ROTOR2_PY", REAL32, 0.0, -100.0, 100.0, "m", "Position of rotor 2, Y (right)", G)
define("CA_ROTOR2_PZ", REAL32, 0.0, -100.0, 100.0, "m", "Position of rotor 2, Z (down)", G)
define("CA_ROTOR2_CT", REAL32, _CT, 0.0, 100.0, "N", "Thrust of rotor 2 at full command", G)
define("CA_ROTOR2_KM", REAL32, -_KM, -1.0, 1.0, "m", "Moment ratio of rotor 2 (yaw moment / thrust), + for CCW", G)
define("CA_ROTOR3_PX", REAL32, -_L, -100.0, 100.0, "m", "Position of rotor 3, X (forward)", G)
define("CA_ROTOR3_PY", REAL32, 0.0, -100.0, 100.0, "m", "Position of rotor 3, Y (right)", G)
define("CA_ROTOR3_PZ", REAL32, 0.0, -100.0, 100.0, "m", "Position of rotor 3, Z (down)", G)
define("CA_ROTOR3_CT", REAL32, _CT, 0.0, 100.0, "N", "Thrust of rotor 3 at full command", G)
define("CA_ROTOR3_KM", REAL32, -_KM, -1.0, 1.0, "m", "Moment ratio of rotor 3 (yaw moment / thrust), + for CCW", G)
# The per-rotor parameters above, rotor by rotor: (PX, PY, PZ, CT, KM).
ROTOR_PARAMS = tuple(tuple(f"CA_ROTOR{n}_{key}" for key in ("PX", "PY", "PZ", "CT", "KM")) for n in range(4))

define("CA_MOT_IDLE", REAL32, 0.1, 0.0, 0.3, "",
       "Motor command while armed and idle (u, 0..1; the allocator's lower bound, like PWM_MIN)", G)
define("THR_MDL_FAC", REAL32, 1.0, 0.0, 1.0, "",
       "Thrust model factor: thrust = (1-f)*u + f*u^2 (1 = quadratic, matches the plant's "
       "thrust = CT*u^2)", "PWM Outputs")
