"""ATT_CTRL_MODE and the seed attitude laws' gains (our names; PX4 has none of these).

Mode 0 is PX4's cascade (MC_* parameters). Modes 1 and 2 replace the attitude P + rate PID
with the seeds' laws, which output body torque (N m) through the vehicle model (VEH_*):

* 1, Euler-angle PID (seeds 000/002): tau = I * (P*e + I*int(e) + D*(rate_d - rate)).
  The gains are angular accelerations per error (model-scaled), so one set fits every
  airframe; seed 000's Table II converts with its l and I (see fcu/control/README.md).
* 2, backstepping (seed 000, Bouabdallah form) with c1..c6 [1/s]; the closed loop of an
  axis has poles near -c1 and -c2 (roll), -c3 and -c4 (pitch), -c5 and -c6 (yaw).
* 3, seed 001's angle PD/PID (controller.m: Kd 4, Kp 3, Ki 5.5), gains in angular acceleration
  per error like mode 1; ANG_KI = 0 is its PD, and its printed sign (- Ki) is ANG_KI = -5.5
  (unstable: a closed-loop root at +0.80 rad/s). Attitude setpoints that do not come from the
  position controller get controller.m's thrust: divided by cos(roll) cos(pitch).
"""

from ..registry import INT32, REAL32, define

G = "Attitude Law"

define("ATT_CTRL_MODE", INT32, 0, 0, 3, "", "Attitude control law", G,
       values=((0, "PX4 cascade (quaternion P + rate PID)"), (1, "Euler-angle PID (seeds 000/002)"),
               (2, "Backstepping (seed 000)"), (3, "Angle PD/PID (seed 001)")))
define("EUL_ROLL_P", REAL32, 150.0, 0.0, 100000.0, "1/s^2", "Euler PID roll: P (rad/s^2 per rad)", G)
define("EUL_ROLL_I", REAL32, 10.0, 0.0, 100000.0, "1/s^3", "Euler PID roll: I (rad/s^2 per rad s)", G)
define("EUL_ROLL_D", REAL32, 22.0, 0.0, 10000.0, "1/s", "Euler PID roll: D (rad/s^2 per rad/s)", G)
define("EUL_PITCH_P", REAL32, 150.0, 0.0, 100000.0, "1/s^2", "Euler PID pitch: P (rad/s^2 per rad)", G)
define("EUL_PITCH_I", REAL32, 10.0, 0.0, 100000.0, "1/s^3", "Euler PID pitch: I (rad/s^2 per rad s)", G)
define("EUL_PITCH_D", REAL32, 22.0, 0.0, 10000.0, "1/s", "Euler PID pitch: D (rad/s^2 per rad/s)", G)
define("EUL_YAW_P", REAL32, 36.0, 0.0, 100000.0, "1/s^2", "Euler PID yaw: P (rad/s^2 per rad)", G)
define("EUL_YAW_I", REAL32, 3.0, 0.0, 100000.0, "1/s^3", "Euler PID yaw: I (rad/s^2 per rad s)", G)
define("EUL_YAW_D", REAL32, 12.0, 0.0, 10000.0, "1/s", "Euler PID yaw: D (rad/s^2 per rad/s)", G)
define("EUL_I_LIM", REAL32, 30.0, 0.0, 10000.0, "rad/s^2", "Euler PID integrator limit (angular acceleration)", G)
define("BS_C1", REAL32, 8.0, 0.0, 1000.0, "1/s", "Backstepping gain c1", G)
define("BS_C2", REAL32, 20.0, 0.0, 1000.0, "1/s", "Backstepping gain c2", G)
define("BS_C3", REAL32, 8.0, 0.0, 1000.0, "1/s", "Backstepping gain c3", G)
define("BS_C4", REAL32, 20.0, 0.0, 1000.0, "1/s", "Backstepping gain c4", G)
define("BS_C5", REAL32, 4.0, 0.0, 1000.0, "1/s", "Backstepping gain c5", G)
define("BS_C6", REAL32, 14.0, 0.0, 1000.0, "1/s", "Backstepping gain c6", G)
define("ANG_KP", REAL32, 3.0, 0.0, 1000.0, "1/s^2", "Seed 001 angle PID: Kp (rad/s^2 per rad)", G)
define("ANG_KI", REAL32, 5.5, -100.0, 1000.0, "1/s^3",
       "Seed 001 angle PID: Ki (rad/s^2 per rad s); 0 = its PD, -5.5 = its printed sign (unstable)", G)
define("ANG_KD", REAL32, 4.0, 0.0, 1000.0, "1/s", "Seed 001 angle PID: Kd (rad/s^2 per rad/s)", G)
define("ANG_I_LIM", REAL32, 30.0, 0.0, 10000.0, "rad/s^2", "Seed 001 angle PID: integrator limit", G)
