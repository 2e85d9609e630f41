"""Mission storage (here) and the MAVLink mission protocol server (fcu/mavlink/mission.py)."""
