"""The MAVLink micro-protocol clients (commands, missions, parameters) and the flight modes and wait conditions."""
