"""Control laws: pure cores, no I/O, no clocks (see README.md).

position (PX4 PositionControl) -> attitude (PX4 quaternion P, or the seeds' Euler PID /
backstepping, ATT_CTRL_MODE) -> rate (PX4 rate PID) -> mixer (PX4 control allocation).

Import the modules themselves (`fcuemu.fcu.control.mixer`, ...): the package re-exports nothing,
so whoever needs one table (the launcher: the mixer's rotor parameters) does not load every law.
"""
