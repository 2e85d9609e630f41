"""The current flight mode allows arming, and no failsafe is active."""


def check(c, t_us):
    if not c.mode.can_arm:
        return f"arming not allowed in {c.mode.name}"
    if c.mode.needs_manual and not c.manual_fresh(t_us):
        return f"{c.mode.name} needs manual control input (MANUAL_CONTROL)"
    if c.failsafe:
        return f"failsafe active: {c.failsafe}"
    return None
