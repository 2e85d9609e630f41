"""sim: the physics plant (rigid body, motors, battery, environment, sensors) and its HIL link.

Never imports fcu, groundstation or tools (a test checks it). See sim/README.md.
"""
