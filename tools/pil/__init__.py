"""PIL-style lockstep verification: the firmware as deployed (fcu process over MAVLink) against MIL."""
