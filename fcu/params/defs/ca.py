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
# PX4 quad +: motor 1 right (CCW), 2 left (CCW), 3 front (CW), 4 rear (CW)
_ROTORS = ((0.0, _L, _KM), (0.0, -_L, _KM), (_L, 0.0, -_KM), (-_L, 0.0, -_KM))

define("CA_AIRFRAME", INT32, 0, 0, 0, "", "Airframe type for control allocation", G,
       values=((0, "Multirotor"),))
define("CA_ROTOR_COUNT", INT32, 4, 1, 4, "", "Number of rotors", G)
for _n, (_px, _py, _km) in enumerate(_ROTORS):
    define(f"CA_ROTOR{_n}_PX", REAL32, _px, -100.0, 100.0, "m", f"Position of rotor {_n}, X (forward)", G)
    define(f"CA_ROTOR{_n}_PY", REAL32, _py, -100.0, 100.0, "m", f"Position of rotor {_n}, Y (right)", G)
    define(f"CA_ROTOR{_n}_PZ", REAL32, 0.0, -100.0, 100.0, "m", f"Position of rotor {_n}, Z (down)", G)
    define(f"CA_ROTOR{_n}_CT", REAL32, _CT, 0.0, 100.0, "N", f"Thrust of rotor {_n} at full command", G)
    define(f"CA_ROTOR{_n}_KM", REAL32, _km, -1.0, 1.0, "m",
           f"Moment ratio of rotor {_n} (yaw moment / thrust), + for CCW", G)
define("CA_MOT_IDLE", REAL32, 0.1, 0.0, 0.3, "",
       "Motor command while armed and idle (u, 0..1; the allocator's lower bound, like PWM_MIN)", G)
define("THR_MDL_FAC", REAL32, 1.0, 0.0, 1.0, "",
       "Thrust model factor: thrust = (1-f)*u + f*u^2 (1 = quadratic, matches the plant's "
       "thrust = CT*u^2)", "PWM Outputs")
