"""Injected failures, where the physical part would fail: the sensors' outputs, the motors, the battery.

The pairs modelled are `iolib.wire.SIM_FAILURES` (MAV_CMD_INJECT_FAILURE's unit and type, relayed by
the fcu or set by a scenario); the plant asks this object what its sensors, motors and battery do:

  sensor  off      no new samples: HIL_SENSOR's fields_updated bits of that sensor stay clear (the
                   values on the wire are the last ones delivered); GPS: no HIL_GPS
          stuck    the value delivered when the failure began, repeated at the sensor's rate
          garbage  values spread at random over the sensor's range (seeded: a run stays a function
                   of its seed and the failure times)
  battery off      the power module stops reporting (no BATTERY_STATUS)
          wrong    one cell fails: the pack's open-circuit voltage loses that cell (sim.battery)
  motor   off      the motor stops (its speed command is 0)
          stuck    the motor keeps the speed it had when the failure began
          wrong    a weak motor: half the thrust and torque at a given speed

FAILURE_TYPE_OK clears a unit (instance 0: every motor). One instance of each sensor exists
(instance 0 or 1); motors are 1..N. Everything here is plain attributes, so a plant pickles
with the failures in force.
"""

from __future__ import annotations

from fcuemu.iolib.wire import FAILURE_TYPES, FAILURE_UNITS, SIM_FAILURES

from .rng import NormalStream

OK, OFF, STUCK, GARBAGE, WRONG = (FAILURE_TYPES[k] for k in ("ok", "off", "stuck", "garbage", "wrong"))
SENSORS = ("gyro", "accel", "mag", "baro", "gps", "battery")
UNIT_NAMES = {v: k for k, v in FAILURE_UNITS.items()}
TYPE_NAMES = {v: k for k, v in FAILURE_TYPES.items()}
WEAK_MOTOR_EFFICIENCY = 0.5
# Full scales of the garbage values (typical MEMS ranges; the barometer's in hPa).
ACCEL_FS_M_S2 = 16 * 9.80665
GYRO_FS_RAD_S = 34.9   # 2000 deg/s
MAG_FS_GAUSS = 4.0
BARO_HPA = (300.0, 1100.0)


class FailureError(ValueError):
    """A failure the plant cannot apply; `unsupported` says whether the pair is not modelled at all
    (MAV_RESULT_UNSUPPORTED) rather than asked of an instance that does not exist (DENIED)."""

    def __init__(self, text: str, unsupported: bool = False):
        super().__init__(text)
        self.unsupported = unsupported


class SimFailures:
    def __init__(self, seed: int, n_motors: int):
        self.mode = dict.fromkeys(SENSORS, OK)
        self.motor = [OK] * n_motors
        self.motor_hold_rad_s = [0.0] * n_motors
        self.sensors_active = False
        self.motors_active = False
        self.held: dict = {}      # unit -> the value a stuck sensor repeats
        self._seed = seed
        self._stream = None       # the garbage values' stream, made when first needed

    # -- injection ----------------------------------------------------------------------------
    def set(self, unit: int, ftype: int, instance: int, last_reading, rotor_w) -> str:
        """Apply (unit, type) to `instance`; returns what changed, in words. FailureError if not possible."""
        name = UNIT_NAMES.get(unit)
        if ftype != OK and (unit, ftype) not in SIM_FAILURES:
            raise FailureError(f"{name or f'unit {unit}'} {TYPE_NAMES.get(ftype, f'type {ftype}')} "
                               "is not modelled", unsupported=True)
        if name == "motor":
            return self._set_motor(ftype, instance, rotor_w)
        if name not in self.mode:
            raise FailureError(f"unit {unit} is not modelled", unsupported=True)
        if instance not in (0, 1):
            raise FailureError(f"{name}: no instance {instance} (one {name}, instance 1)")
        self.mode[name] = ftype
        if ftype == STUCK:
            self.held[name] = _held_value(name, last_reading)
        self.sensors_active = any(v != OK for v in self.mode.values())
        return f"{name} {TYPE_NAMES[ftype]}"

    def _set_motor(self, ftype: int, instance: int, rotor_w) -> str:
        n = len(self.motor)
        if not 0 <= instance <= n:
            raise FailureError(f"motor: no instance {instance} (motors 1..{n}, 0 = all)")
        for i in range(n) if instance == 0 else (instance - 1,):
            self.motor[i] = ftype
            self.motor_hold_rad_s[i] = rotor_w[i]
        self.motors_active = any(v != OK for v in self.motor)
        return f"motor {instance or 'all'} {TYPE_NAMES[ftype]}"

    def efficiency(self, i: int) -> float:
        return WEAK_MOTOR_EFFICIENCY if self.motor[i] == WRONG else 1.0

    # -- what the parts do ----------------------------------------------------------------------
    def motor_commands(self, w_cmd) -> tuple:
        out = list(w_cmd)
        for i, m in enumerate(self.motor):
            if m == OFF:
                out[i] = 0.0
            elif m == STUCK:
                out[i] = self.motor_hold_rad_s[i]
        return tuple(out)

    def imu(self, accel, gyro, last):
        """(accel, gyro, lost_bits) as the failed IMU delivers them; `last` is the last SensorReading."""
        lost = 0
        ma, mg = self.mode["accel"], self.mode["gyro"]
        if ma != OK:
            if ma == OFF:
                accel, lost = (last.accel_frd_m_s2 if last is not None else accel), 0x7
            elif ma == STUCK:
                accel = self.held["accel"]
            else:
                accel = self._garbage3(ACCEL_FS_M_S2)
        if mg != OK:
            if mg == OFF:
                gyro, lost = (last.gyro_frd_rad_s if last is not None else gyro), lost | 0x38
            elif mg == STUCK:
                gyro = self.held["gyro"]
            else:
                gyro = self._garbage3(GYRO_FS_RAD_S)
        return accel, gyro, lost

    def mag(self, value):
        """A due magnetometer sample as delivered, or None when the magnetometer is off."""
        m = self.mode["mag"]
        if m == OFF:
            return None
        if m == STUCK:
            return self.held["mag"]
        if m == GARBAGE:
            return self._garbage3(MAG_FS_GAUSS)
        return value

    def baro(self, value, isa_altitude_m):
        """A due barometer sample (hPa, alt, temp) as delivered, or None when off."""
        m = self.mode["baro"]
        if m == OFF:
            return None
        if m == STUCK:
            return self.held["baro"]
        if m == GARBAGE:
            lo, hi = BARO_HPA
            u = min(1.0, max(0.0, 0.5 + 0.25 * self._draw(1)[0]))
            p = lo + (hi - lo) * u
            return (p, isa_altitude_m(p * 100.0), value[2])
        return value

    def _draw(self, n: int) -> list:
        if self._stream is None:
            self._stream = NormalStream(self._seed, "failures", batch=256)
        return self._stream.take(n)

    def _garbage3(self, fs: float):
        a, b, c = self._draw(3)
        return (_clip(0.5 * fs * a, fs), _clip(0.5 * fs * b, fs), _clip(0.5 * fs * c, fs))


def _clip(v: float, fs: float) -> float:
    return fs if v > fs else (-fs if v < -fs else v)


def _held_value(name: str, r):
    """What a sensor sticks at: its last delivered value."""
    if name == "accel":
        return r.accel_frd_m_s2
    if name == "gyro":
        return r.gyro_frd_rad_s
    if name == "mag":
        return r.mag_frd_gauss
    if name == "baro":
        return (r.abs_pressure_hpa, r.pressure_alt_m, r.temperature_c)
    return None
