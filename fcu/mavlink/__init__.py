"""The fcu's MAVLink side: transports, endpoints, the HIL link to the sim, and the vehicle interface."""
