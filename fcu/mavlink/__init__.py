"""The fcu's MAVLink side: endpoints, link specs and link emulation, the HIL link to the sim, and the vehicle
interface (the byte transports are fcuemu.iolib.transport)."""
