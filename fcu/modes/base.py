"""What every flight mode shares: the interface, requirements, and a smooth straight-line approach.

A mode is a small object over a narrow context (fcu/modes/context.py): `enter()` when
selected, `update()` once per navigator tick returning the setpoint for the controllers (a
TrajectorySetpoint, or for the manual and attitude-offboard modes an attitude/rates
setpoint), `exit()` when left. What the commander does with a mode (entry requirements,
landed state, auto-disarm, takeoff handling) is chosen by the mode's attributes, never by
its name. PX4 equivalents: one FlightTask / navigator mode each.
"""

from __future__ import annotations

import math

from fcuemu.iolib.wire import PX4_MODES, custom_mode

from ..topics import NAN, TrajectorySetpoint


class Mode:
    name = "?"  # the PX4 mode name; its main / sub numbers come from the wire contract
    main = 0  # PX4 custom main mode
    sub = 0  # PX4 custom sub mode
    # What the mode needs before it may be entered (the commander checks).
    needs_attitude = True
    needs_local = False
    needs_global = False
    needs_home = False
    needs_manual = False  # the pilot's sticks fly it (base_mode MANUAL_INPUT_ENABLED)
    needs_offboard = False
    needs_mission = False
    needs_armed = False
    can_arm = False  # PX4 allows arming in manual, position and some auto modes
    auto = False  # base_mode AUTO_ENABLED / GUIDED
    position_controlled = True  # the position controller runs (else attitude/rate setpoints)
    # Behaviour the commander and the takeoff handling take from the mode.
    taking_off = False  # EXTENDED_SYS_STATE: TAKEOFF while in the air
    landing = False  # EXTENDED_SYS_STATE: LANDING while in the air
    idles_on_touchdown = False  # a landing mode: once landed, the motors idle until the auto-disarm
    disarms_when_landed = False  # auto-disarm after COM_DISARM_LAND even without a detected takeoff
    repositions = False  # flies DO_REPOSITION targets
    orbits = False  # flies DO_ORBIT requests
    then: str | None = None  # the mode to switch to once `completed`
    completed_text = ""  # said when it completes

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if cls.name in PX4_MODES:
            cls.main, cls.sub = PX4_MODES[cls.name]

    def __init__(self, ctx):
        self.ctx = ctx  # fcu/modes/context.py ModeContext
        self.completed = False

    @property
    def custom_mode(self) -> int:
        return custom_mode(self.main, self.sub)

    def enter(self, t_us: int) -> None:
        pass

    def exit(self, t_us: int) -> None:
        pass

    def update(self, t_us: int, dt: float):
        raise NotImplementedError

    def on_landed(self, t_us: int) -> None:
        """The land detector fired while this mode flies."""

    # Shared helpers -------------------------------------------------------
    def hold_here(self, t_us: int) -> TrajectorySetpoint:
        """A setpoint that holds the current position and heading."""
        e = self.ctx.estimate
        return TrajectorySetpoint(t_us, e.pos_ned_m, (0.0, 0.0, 0.0), (NAN, NAN, NAN), e.yaw_rad, NAN)


def wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Approach:
    """Moves a setpoint from `start` to `target` along the straight line, like a trajectory generator.

    Speed rises at `accel_m_s2`, cruises at the largest speed whose horizontal and
    vertical components respect the limits, and falls so that it stops at the
    target (v = sqrt(2 a d)). The position controller gets position, velocity and
    acceleration feed-forward (as PX4's trajectory generator gives it), so it tracks
    without lag and without overshoot. `update` returns (pos, vel, acc).
    """

    def __init__(self, start, target, speed_xy_m_s, speed_up_m_s, speed_down_m_s, accel_m_s2):
        self.start = tuple(start)
        self.target = tuple(target)
        d = [t - s for s, t in zip(self.start, self.target)]
        self.length = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
        self.dir = tuple(c / self.length for c in d) if self.length > 1e-6 else (0.0, 0.0, 0.0)
        self.speed_up = speed_up_m_s
        self.speed_down = speed_down_m_s
        self.accel = accel_m_s2
        self.s = 0.0
        self.v = 0.0
        self.set_speed_xy(speed_xy_m_s)

    def set_speed_xy(self, speed_xy_m_s: float) -> None:
        """Change the horizontal cruise speed (DO_CHANGE_SPEED) without restarting."""
        h = math.hypot(self.dir[0], self.dir[1])
        vz = self.dir[2]
        limits = [speed_xy_m_s / h if h > 1e-6 else math.inf]
        if vz < -1e-6:
            limits.append(self.speed_up / -vz)
        elif vz > 1e-6:
            limits.append(self.speed_down / vz)
        self.v_max = max(0.1, min(limits))

    @property
    def done(self) -> bool:
        return self.s >= self.length

    def update(self, dt: float):
        remaining = self.length - self.s
        if remaining <= 0.0:
            self.v = 0.0
            return self.target, _ZERO, _ZERO
        v_stop = math.sqrt(2.0 * self.accel * remaining)
        v_old = self.v
        self.v = min(self.v + self.accel * dt, self.v_max, v_stop)
        self.s = min(self.length, self.s + self.v * dt)
        if self.s >= self.length:
            return self.target, _ZERO, _ZERO
        a = (self.v - v_old) / dt if dt > 0 else 0.0
        pos = tuple(s0 + c * self.s for s0, c in zip(self.start, self.dir))
        return pos, tuple(c * self.v for c in self.dir), tuple(c * a for c in self.dir)


_ZERO = (0.0, 0.0, 0.0)
