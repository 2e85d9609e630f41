"""ATT_CTRL_MODE and the seed attitude laws' gains (our names; PX4 has none of these).

Mode 0 is PX4's cascade (MC_* parameters). Modes 1 and 2 replace the attitude P + rate PID
with the seeds' laws, which output body torque (N m) through the vehicle model (VEH_*):

* 1, Euler-angle PID (seeds 000/002): tau = I * (P*e + I*int(e) + D*(rate_d - rate)).
  The gains are angular accelerations per error (model-scaled), so one set fits every
  airframe; seed 000's Table II converts with its l and I (see fcu/control/README.md).
* 2, backstepping (seed 000, Bouabdallah form) with c1..c6 [1/s]; the closed loop of an
  axis has poles near -c1 and -c2 (roll), -c3 and -c4 (pitch), -c5 and -c6 (yaw).
"""

from ..registry import INT32, REAL32, define

G = "Attitude Law"

define("ATT_CTRL_MODE", INT32, 0, 0, 2, "", "Attitude control law", G,
       values=((0, "PX4 cascade (quaternion P + rate PID)"), (1, "Euler-angle PID (seeds 000/002)"),
               (2, "Backstepping (seed 000)")))
for _ax, _p, _i, _d in (("ROLL", 150.0, 10.0, 22.0), ("PITCH", 150.0, 10.0, 22.0), ("YAW", 36.0, 3.0, 12.0)):
    define(f"EUL_{_ax}_P", REAL32, _p, 0.0, 100000.0, "1/s^2", f"Euler PID {_ax.lower()}: P (rad/s^2 per rad)", G)
    define(f"EUL_{_ax}_I", REAL32, _i, 0.0, 100000.0, "1/s^3", f"Euler PID {_ax.lower()}: I (rad/s^2 per rad s)", G)
    define(f"EUL_{_ax}_D", REAL32, _d, 0.0, 10000.0, "1/s", f"Euler PID {_ax.lower()}: D (rad/s^2 per rad/s)", G)
define("EUL_I_LIM", REAL32, 30.0, 0.0, 10000.0, "rad/s^2", "Euler PID integrator limit (angular acceleration)", G)
for _n, _c in enumerate((8.0, 20.0, 8.0, 20.0, 4.0, 14.0), start=1):
    define(f"BS_C{_n}", REAL32, _c, 0.0, 1000.0, "1/s", f"Backstepping gain c{_n}", G)
