"""Battery parameters (PX4's BAT1_* names without the index, as PX4 accepted until v1.12; plus thresholds)."""

from ..registry import INT32, REAL32, define

define("BAT_N_CELLS", INT32, 3, 1, 16, "", "Number of cells in series")
define("BAT_V_CHARGED", REAL32, 4.2, 3.0, 5.0, "V", "Cell voltage when full")
define("BAT_V_EMPTY", REAL32, 3.5, 2.5, 4.2, "V", "Cell voltage when empty (under load)")
define("BAT_R_INTERNAL", REAL32, 0.01, 0.0, 1.0, "Ohm", "Pack internal resistance (load compensation)")
define("BAT_CAPACITY", REAL32, 2200.0, -1.0, 100000.0, "mAh", "Pack capacity (-1: voltage-based estimate only)")
define("BAT_LOW_THR", REAL32, 0.15, 0.12, 0.5, "", "Low battery warning at this remaining fraction")
define("BAT_CRIT_THR", REAL32, 0.07, 0.05, 0.25, "", "Critical: failsafe action (COM_LOW_BAT_ACT) at this fraction")
define("BAT_EMERGEN_THR", REAL32, 0.05, 0.03, 0.1, "", "Emergency: land at this remaining fraction")
