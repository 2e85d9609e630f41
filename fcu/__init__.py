"""fcu: the firmware process. A fixed-rate, PX4-like flight controller that talks MAVLink only."""
