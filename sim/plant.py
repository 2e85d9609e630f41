"""The plant: one vehicle's physics, sensors, battery and disturbances, stepped in fixed time.

    plant = Plant(load_airframe("luukkonen"), PlantConfig(seed=0))
    plant.set_actuators(controls, armed)      # every control period
    plant.step(4000)                          # advance 4 ms (a multiple of physics_dt_us)
    s = plant.sample_sensors(); g = plant.sample_gps()

Each physics step: gusts advance (wind held over the step), fixed-step RK4 (sim.integrator),
quaternion renormalised, ground contact projected (sim.environment), obstacle contact (sim.contact),
battery drained.
Time is an integer count of microseconds. Nothing here reads a clock or does I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from fcuemu.iolib.wire import FAILURE_TYPES, FAILURE_UNITS
from fcuemu.iolib.wire import FAULTS as WIRE_FAULTS

from .airframe import Airframe
from .battery import Battery, BatteryReading
from .contact import ObstacleContact
from .dynamics import (G0, N_STATE, P, PZ, Q, QW, QX, QY, QZ, R, VX, VY, VZ, W1, W2, W3, W4, Model,
                       quat_from_euler, rest_state, specific_force_frd, world_to_body)
from .environment import ZURICH_MAG_NED_GAUSS, Wind, ground_contact, isa_altitude_m
from .faults import OFF, OK, STUCK, FailureError, SimFailures
from .geodesy import LocalFrame
from .integrator import make_rk4
from .motors import clamp_speed_commands, commands_from_controls
from .rng import NormalStream
from .sensors.baro import Baro
from .sensors.gps import Gps
from .sensors.imu import Imu
from .sensors.mag import Mag
from .sensors.readings import (ACCEL_BITS, BARO_BITS, GYRO_BITS, MAG_BITS, GpsReading, RangeReading,
                               SensorReading)

__all__ = ["Plant", "PlantConfig", "Truth", "BatteryReading", "SensorReading", "GpsReading", "FAULTS",
           "FailureError"]

FAULTS = tuple(WIRE_FAULTS)  # the faults the plant models, by the names the wire contract gives them
_MOTOR_UNIT, _BATTERY_UNIT = FAILURE_UNITS["motor"], FAILURE_UNITS["battery"]
_WRONG = FAILURE_TYPES["wrong"]
_TYPE_NAMES = {v: k for k, v in FAILURE_TYPES.items()}
_LOST_UNITS = {"gps_lost": (FAILURE_UNITS["gps"], "gps"), "mag_lost": (FAILURE_UNITS["mag"], "mag"),
               "baro_lost": (FAILURE_UNITS["baro"], "baro")}


@dataclass(frozen=True)
class PlantConfig:
    """Run configuration (the airframe holds the vehicle). Home altitude is AMSL (m)."""
    home_lat_deg: float = 47.397742
    home_lon_deg: float = 8.545594
    home_alt_m: float = 488.0
    seed: int = 0
    noise: bool = True
    ground: bool = True
    wind_ned_m_s: tuple = (0.0, 0.0, 0.0)
    gust_std_m_s: float = 0.0
    physics_dt_us: int = 4000
    gps_fix_delay_s: float = 0.0
    initial_pos_ned_m: tuple = (0.0, 0.0, 0.0)
    initial_yaw_rad: float = 0.0
    # The rest of the state at t = 0 (a start in flight): roll and pitch (yaw is initial_yaw_rad),
    # velocity, body rates, and the rotors at hover speed (what carries a vehicle in the air).
    initial_roll_pitch_rad: tuple = (0.0, 0.0)
    initial_vel_ned_m_s: tuple = (0.0, 0.0, 0.0)
    initial_rates_frd_rad_s: tuple = (0.0, 0.0, 0.0)
    initial_rotors_hover: bool = False
    # Environment constants and the battery at t = 0:
    gravity_m_s2: float = G0
    mag_field_ned_gauss: tuple = ZURICH_MAG_NED_GAUSS
    gust_tau_s: float = 2.0          # assumed: gust correlation time (Dryden L/V ~ 20 m / 10 m/s)
    initial_soc: float = 1.0         # battery state of charge at t = 0
    # Obstacles and the range sensor (sim/world.py); None: an open field (nothing is computed).
    world: object = None

    def __post_init__(self):
        if not (isinstance(self.physics_dt_us, int) and self.physics_dt_us > 0):
            raise ValueError(f"physics_dt_us must be a positive integer, got {self.physics_dt_us!r}")
        if not (self.gust_tau_s > 0 and self.gravity_m_s2 > 0 and self.gps_fix_delay_s >= 0):
            raise ValueError("gust_tau_s and gravity_m_s2 must be positive, gps_fix_delay_s >= 0")


class Truth(NamedTuple):
    q_wxyz: tuple[float, float, float, float]
    rates_frd_rad_s: tuple[float, float, float]
    pos_ned_m: tuple[float, float, float]
    vel_ned_m_s: tuple[float, float, float]
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    accel_frd_m_s2: tuple[float, float, float]  # true specific force
    time_us: int = 0
    on_ground: bool = False


def initial_state_fields(pos_ned_m=(0.0, 0.0, 0.0), vel_ned_m_s=(0.0, 0.0, 0.0), attitude_deg=(0.0, 0.0, 0.0),
                         rates_deg_s=(0.0, 0.0, 0.0)) -> dict:
    """PlantConfig fields of an initial state (attitude roll, pitch, yaw in deg; body rates in deg/s).
    A start above the ground plane has its rotors at hover speed."""
    roll, pitch, yaw = (math.radians(float(v)) for v in attitude_deg)
    return {"initial_pos_ned_m": tuple(map(float, pos_ned_m)), "initial_yaw_rad": yaw,
            "initial_roll_pitch_rad": (roll, pitch), "initial_vel_ned_m_s": tuple(map(float, vel_ned_m_s)),
            "initial_rates_frd_rad_s": tuple(math.radians(float(v)) for v in rates_deg_s),
            "initial_rotors_hover": float(pos_ned_m[2]) < 0.0}


def initial_state(af: Airframe, cfg: PlantConfig) -> list:
    """The state at t = 0 from the configuration (sim.dynamics order)."""
    roll, pitch = cfg.initial_roll_pitch_rad
    w = af.hover_omega_rad_s(cfg.gravity_m_s2) if cfg.initial_rotors_hover else 0.0
    return [*map(float, cfg.initial_pos_ned_m), *map(float, cfg.initial_vel_ned_m_s),
            *quat_from_euler(roll, pitch, cfg.initial_yaw_rad), *map(float, cfg.initial_rates_frd_rad_s),
            w, w, w, w]


def _whole_us(dt_us) -> int:
    i = int(dt_us)
    if i != dt_us:
        raise ValueError(f"time steps are whole microseconds, got {dt_us!r}")
    return i


class Plant:
    def __init__(self, airframe: Airframe, config: PlantConfig = PlantConfig()):
        self.airframe = af = airframe
        self.config = cfg = config
        self.frame = LocalFrame(cfg.home_lat_deg, cfg.home_lon_deg, cfg.home_alt_m)
        self._pdt_us = cfg.physics_dt_us
        self._h = cfg.physics_dt_us * 1e-6
        self._g = cfg.gravity_m_s2
        self._ground = cfg.ground and af.effects.ground
        self._efficiency = [1.0, 1.0, 1.0, 1.0]
        self._torque = (0.0, 0.0, 0.0)
        self._failures = SimFailures(cfg.seed, len(af.rotors))
        self._last_reading = None
        self._build_model()
        self._wind = Wind(cfg.wind_ned_m_s, cfg.gust_std_m_s, cfg.gust_tau_s, NormalStream(cfg.seed, "wind"))
        self._imu = Imu(af.sensors.accel, af.sensors.gyro, cfg.seed, cfg.noise)
        self._mag = Mag(af.sensors.mag, cfg.mag_field_ned_gauss, cfg.seed, cfg.noise)
        self._baro = Baro(af.sensors.baro, cfg.seed, cfg.noise)
        self._gps = Gps(af.sensors.gps, self.frame, cfg.seed, cfg.noise, cfg.gps_fix_delay_s)
        self._battery = Battery(af.battery, cfg.initial_soc)
        self._w_cmd = (0.0, 0.0, 0.0, 0.0)
        self.time_us = 0
        # The world: contact with an obstacle (sim/contact.py: the vehicle a sphere of its arm radius),
        # the range sensor.
        w = cfg.world
        self._obstacles = ObstacleContact(w, af.arm_radius_m) if w is not None and w.obstacles else None
        self._range = None
        if w is not None and w.range_sensor is not None:
            from .sensors.common import Schedule

            rs = w.range_sensor
            self._range = (rs, Schedule(rs.rate_hz), NormalStream(cfg.seed, "range"), rs.sector_angles_rad())
        self._x = rest_state(cfg.initial_pos_ned_m, cfg.initial_yaw_rad)
        self._i_arm = [0.0, 0.0, 0.0, 0.0]  # DC motor model: armature currents (A)
        self._on_ground = False
        if (any(cfg.initial_roll_pitch_rad) or any(cfg.initial_vel_ned_m_s) or any(cfg.initial_rates_frd_rad_s)
                or cfg.initial_rotors_hover):
            self.set_state(initial_state(af, cfg))
        else:
            self._contact()
        self._mag_value = (0.0, 0.0, 0.0)
        self._baro_value = (0.0, 0.0, 0.0)
        self._held = None  # (qw, qx, qy, qz) while held still in a pose
        self._hold_next = False  # a pose change waiting for the next physics step
        if self._obstacles is not None:
            self._x = self._obstacles.check(self._x, self.time_us)

    # -- snapshots (sim/snapshot.py): the state without the code built from it -------------
    _DERIVED = ("model", "_rk4", "_dc", "_kq")  # rebuilt from the airframe, gravity, efficiencies, torque

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k not in self._DERIVED}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.clear()
        self.__dict__.update(state)
        self._build_model()

    # -- configuration -----------------------------------------------------
    def _build_model(self) -> None:
        f = self._failures
        eff = tuple(e * f.efficiency(i) for i, e in enumerate(self._efficiency))
        self.model = Model(self.airframe, self._g, eff, self._torque)
        self._rk4 = make_rk4(self.model)
        self._dc = self.model.dc is not None
        self._kq = self.model.kq

    def _contact(self) -> None:
        if self._ground:
            self._x, self._on_ground = ground_contact(self._x)
        else:
            self._on_ground = False

    def set_state(self, x) -> None:
        """Replace the state (17 floats, sim.dynamics order); quaternion renormalised, ground applied."""
        x = [float(v) for v in x]
        if len(x) != N_STATE or not all(math.isfinite(v) for v in x):
            raise ValueError(f"state must be {N_STATE} finite floats")
        n = math.sqrt(sum(v * v for v in x[QW:QZ + 1]))
        if n == 0.0:
            raise ValueError("state quaternion is zero")
        x[QW:QZ + 1] = [v / n for v in x[QW:QZ + 1]]
        x[W1:] = [min(max(v, 0.0), self.model.omega_max_rad_s) for v in x[W1:]]
        self._x = x
        if self._dc:  # the currents that carry the rotors' load at these speeds
            self._i_arm = [self.model.dc.steady_current(w, k) for w, k in zip(x[W1:], self.model.kq)]
        self._contact()
        if self._obstacles is not None:
            self._x = self._obstacles.check(self._x, self.time_us)

    def set_wind(self, wind_ned_m_s, gust_std_m_s: float = 0.0) -> None:
        self._wind.set(wind_ned_m_s, gust_std_m_s)

    def set_fault(self, name: str, value) -> None:
        """motor<i>_efficiency: thrust and torque of PX4 motor i scaled by value in [0, 1];
        gps_lost / mag_lost / baro_lost: the sensor stops producing samples while true
        (the same as failure (gps|mag|baro, off))."""
        if name in _LOST_UNITS:
            self.set_failure(_LOST_UNITS[name][0], 0, OFF if value else OK)
            return
        if name.startswith("motor") and name.endswith("_efficiency") and name[5:-11].isdigit():
            i = int(name[5:-11])
            v = float(value)
            if 1 <= i <= 4 and 0.0 <= v <= 1.0:
                self._efficiency[i - 1] = v
                self._build_model()
                return
            raise ValueError(f"fault {name}: motor 1..4 and efficiency in [0, 1] (got {value!r})")
        raise ValueError(f"unknown fault {name!r}; known: {', '.join(FAULTS)}")

    def set_failure(self, unit: int, instance: int, ftype: int) -> str:
        """MAV_CMD_INJECT_FAILURE's (unit, type) on instance (0 = all) in the part that fails
        (sim/faults.py); returns what changed. FailureError (`.unsupported`) if it cannot be applied."""
        f = self._failures
        if ftype == STUCK and unit != _MOTOR_UNIT and self._last_reading is None:
            raise FailureError("no sensor sample yet to hold")
        what = f.set(unit, ftype, instance, self._last_reading, self._x[W1:])
        if unit == _MOTOR_UNIT:
            self._build_model()
        elif unit == _BATTERY_UNIT:
            self._battery.set_failed_cells(1 if f.mode["battery"] == _WRONG else 0)
        return what

    @property
    def failures(self) -> dict:
        """The failures in force: unit name -> type name (motors as motor<i>)."""
        f = self._failures
        out = {k: _TYPE_NAMES[v] for k, v in f.mode.items() if v != OK}
        out.update({f"motor{i + 1}": _TYPE_NAMES[v] for i, v in enumerate(f.motor) if v != OK})
        return out
    def hold_pose(self, roll_pitch_yaw_rad) -> None:
        """Hold the vehicle still in an attitude (roll, pitch, yaw rad) where it is, as a person holds it
        on a bench (a calibration's sides); None lets it go. Applies from the next physics step, so
        the sample the firmware is answering is never changed under it (deterministic at any speed)."""
        if roll_pitch_yaw_rad is None:
            self._hold_next = None
        else:
            r, p, y = (float(v) for v in roll_pitch_yaw_rad)
            if not all(math.isfinite(v) for v in (r, p, y)):
                raise ValueError("pose angles must be finite")
            cr, sr, cp, sp = math.cos(r / 2), math.sin(r / 2), math.cos(p / 2), math.sin(p / 2)
            cy, sy = math.cos(y / 2), math.sin(y / 2)
            self._hold_next = (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                               cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)

    @property
    def held(self) -> bool:
        return self._held is not None

    def set_external_torque(self, torque_frd_nm) -> None:
        """A constant external torque on the body (FRD, N m): a disturbance such as a centre-of-gravity
        offset. (0, 0, 0) removes it."""
        t = tuple(float(v) for v in torque_frd_nm)
        if len(t) != 3 or not all(math.isfinite(v) for v in t):
            raise ValueError(f"external torque must be 3 finite numbers (N m), got {torque_frd_nm!r}")
        self._torque = t
        self._build_model()

    @property
    def external_torque_nm(self) -> tuple:
        return self._torque

    @property
    def motor_current_a(self) -> tuple:
        """DC motor model: the armature currents (A); zeros with the lag model."""
        return tuple(self._i_arm)

    @property
    def faults(self) -> dict:
        out = {f"motor{i + 1}_efficiency": e for i, e in enumerate(self._efficiency)}
        out.update({name: self._failures.mode[unit] == OFF for name, (_, unit) in _LOST_UNITS.items()})
        return out

    # -- inputs -------------------------------------------------------------
    def set_actuators(self, controls, armed: bool) -> None:
        """Normalised motor outputs u in [0, 1] (PX4 motor order) and the armed flag."""
        m = self.model
        self._w_cmd = commands_from_controls(controls, armed, m.omega_min_rad_s, m.omega_max_rad_s)
        if self._failures.motors_active:
            self._w_cmd = self._failures.motor_commands(self._w_cmd)

    def set_rotor_speed_command(self, w_rad_s) -> None:
        """Direct rotor speed commands (rad/s, clamped to [0, omega_max]); the motor lag still applies."""
        self._w_cmd = clamp_speed_commands(w_rad_s, self.model.omega_max_rad_s)
        if self._failures.motors_active:
            self._w_cmd = self._failures.motor_commands(self._w_cmd)

    @property
    def w_cmd(self) -> tuple:
        return self._w_cmd

    # -- time ---------------------------------------------------------------
    def step(self, dt_us: int) -> None:
        """Advance by dt_us, a positive multiple of physics_dt_us."""
        dt_us = _whole_us(dt_us)
        n, rem = divmod(dt_us, self._pdt_us)
        if rem or n <= 0:
            raise ValueError(f"step({dt_us}): must be a positive multiple of physics_dt_us = {self._pdt_us}")
        h = self._h
        for _ in range(n):
            self._physics_step(h)
        self.time_us += dt_us

    def advance(self, dt_us: int) -> None:
        """Advance by any positive dt_us: whole physics steps, then one shorter step for the rest."""
        dt_us = _whole_us(dt_us)
        if dt_us <= 0:
            if dt_us == 0:
                return
            raise ValueError(f"advance({dt_us}): time cannot go backwards")
        n, rem = divmod(dt_us, self._pdt_us)
        if n:
            self.step(n * self._pdt_us)
        if rem:
            self._physics_step(rem * 1e-6)
            self.time_us += rem

    def _physics_step(self, h: float) -> None:
        if self._hold_next is not False:
            self._held, self._hold_next = self._hold_next, False
        wind = self._wind.step(h)
        if self._dc:
            x = self._rk4(self._x, self._w_cmd, h, wind, self._i_arm)
        else:
            x = self._rk4(self._x, self._w_cmd, h, wind)
        if self._held is not None:  # held: still, in the pose, where it was; the rotors spin on
            x = list(self._x[:3]) + [0.0, 0.0, 0.0, *self._held, 0.0, 0.0, 0.0, *x[W1:]]
            self._on_ground = False
        elif self._ground and x[PZ] >= 0.0:
            x, self._on_ground = ground_contact(x)
        else:
            self._on_ground = False
        self._x = x
        if self._obstacles is not None:
            self._x = self._obstacles.check(x, self.time_us, h)
        k1, k2, k3, k4 = self._kq
        w1, w2, w3, w4 = x[W1], x[W2], x[W3], x[W4]
        self._battery.step(k1 * w1 * w1 * w1 + k2 * w2 * w2 * w2 + k3 * w3 * w3 * w3 + k4 * w4 * w4 * w4, h)

    # -- outputs ------------------------------------------------------------
    @property
    def collision(self) -> bool:
        """The vehicle (a sphere of its arm radius) touches an obstacle now (pressed against it, or hitting it)."""
        return self._obstacles is not None and self._obstacles.collision

    @property
    def collisions(self) -> int:
        """How many contacts began so far."""
        return 0 if self._obstacles is None else self._obstacles.collisions

    @property
    def clearance_m(self) -> float:
        """Distance from the vehicle's sphere to the nearest obstacle, before any push-out this step
        (negative: it went into one; inf: no obstacles)."""
        return math.inf if self._obstacles is None else self._obstacles.clearance_m

    def take_world_events(self) -> list:
        """The world's reports since the last call, (time_us, MAVLink severity, text): collisions."""
        return () if self._obstacles is None else self._obstacles.take_events()

    def sample_ranges(self):
        """The range sensor's sectors when a sample is due (sim.world.RangeSensor), else None (and
        always None without a range sensor). Rays are horizontal, in the heading; seeded noise."""
        if self._range is None:
            return None
        rs, schedule, stream, angles = self._range
        if not schedule.due(self.time_us):
            return None
        x = self._x
        qw, qx, qy, qz = x[QW], x[QX], x[QY], x[QZ]
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        world, n, e, alt = self.config.world, x[0], x[1], -x[PZ]
        noise = stream.take(len(angles)) if (rs.noise_std_m > 0 and self.config.noise) else None
        out = []
        for i, a in enumerate(angles):
            r = world.ray_m(n, e, alt, yaw + a)
            if r > rs.max_range_m:
                r = math.inf
            elif noise is not None:
                r = min(max(r + rs.noise_std_m * noise[i], rs.min_range_m), rs.max_range_m)
            else:
                r = max(r, rs.min_range_m)
            out.append(r)
        return RangeReading(self.time_us, tuple(out))

    @property
    def x(self) -> list:
        """A copy of the state (17 floats, index constants in sim.dynamics)."""
        return list(self._x)

    @property
    def on_ground(self) -> bool:
        return self._on_ground

    @property
    def wind_ned_m_s(self) -> tuple:
        """The wind held over the last physics step (constant + gust)."""
        return self._wind.current

    def _specific_force(self) -> tuple[float, float, float]:
        x = self._x
        if self._on_ground or self._held is not None:  # at rest (ground or hands): the support cancels gravity
            return world_to_body(x[QW], x[QX], x[QY], x[QZ], 0.0, 0.0, -self._g)
        return specific_force_frd(x, self.model, self._wind.current)

    def sample_sensors(self) -> SensorReading:
        """IMU every call; magnetometer and barometer when their sample is due (else held values)."""
        t = self.time_us
        x = self._x
        accel, gyro = self._imu.sample(t, self._specific_force(), (x[P], x[Q], x[R]))
        bits = ACCEL_BITS | GYRO_BITS
        f = self._failures
        if not f.sensors_active:
            if self._mag.schedule.due(t):
                self._mag_value = self._mag.sample(t, x[QW], x[QX], x[QY], x[QZ])
                bits |= MAG_BITS
            if self._baro.schedule.due(t):
                self._baro_value = self._baro.sample(t, self.config.home_alt_m - x[PZ])
                bits |= BARO_BITS
        else:  # sim/faults.py: what the failed sensors deliver
            accel, gyro, lost = f.imu(accel, gyro, self._last_reading)
            bits &= ~lost
            if self._mag.schedule.due(t):
                v = f.mag(self._mag.sample(t, x[QW], x[QX], x[QY], x[QZ]))
                if v is not None:
                    self._mag_value = v
                    bits |= MAG_BITS
            if self._baro.schedule.due(t):
                v = f.baro(self._baro.sample(t, self.config.home_alt_m - x[PZ]), isa_altitude_m)
                if v is not None:
                    self._baro_value = v
                    bits |= BARO_BITS
        p_hpa, alt, temp = self._baro_value
        r = self._last_reading = SensorReading(t, accel, gyro, self._mag_value, p_hpa, alt, temp, bits)
        return r

    def sample_gps(self) -> GpsReading | None:
        """A GPS fix when one is due at this time (default 10 Hz), else None; None while the GPS is off."""
        if not self._gps.schedule.due(self.time_us) or self._failures.mode["gps"] == OFF:
            return None
        x = self._x
        return self._gps.sample(self.time_us, x[0:3], x[VX:VZ + 1])

    def truth(self) -> Truth:
        x = self._x
        lat, lon, alt = self.frame.ned_to_geodetic(x[0], x[1], x[2])
        return Truth((x[QW], x[QX], x[QY], x[QZ]), (x[P], x[Q], x[R]), (x[0], x[1], x[2]),
                     (x[VX], x[VY], x[VZ]), lat, lon, alt, self._specific_force(), self.time_us,
                     self._on_ground)

    def battery_reading(self) -> BatteryReading | None:
        """The power module's reading; None while it is off (failure battery off)."""
        if self._failures.mode["battery"] == OFF:
            return None
        return self._battery.reading()
