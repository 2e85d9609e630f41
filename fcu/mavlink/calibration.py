"""Sensor calibration as PX4's commander runs it: MAV_CMD_PREFLIGHT_CALIBRATION and the `[cal]` STATUSTEXTs.

    param1 = 1 gyro, param2 = 1 magnetometer, param5 = 1 accelerometer, param5 = 2 level horizon;
    all zero: cancel the calibration in progress. Baro, RC, airspeed, ESC and temperature
    calibrations are UNSUPPORTED. Armed or already calibrating: TEMPORARILY_REJECTED.

The command is ACCEPTED at once; the procedure then runs in the `calibration` task and
reports as PX4 does, with the texts QGroundControl's and MAVSDK's parsers read:
"[cal] calibration started: 2 <sensor>", "[cal] progress <N>", "[cal] pending: ...",
"[cal] <side> orientation detected", "[cal] <side> side calibration: progress <N>" (mag),
"[cal] <side> side done, rotate to a different side", "[cal] calibration done: <sensor>",
"[cal] calibration failed: <why>", "[cal] calibration cancelled". Results go to the CAL_*
and SENS_BOARD_* parameters (saved with the others), and from the next sample on the
firmware applies them (fcu/sensors/correction.py). Arming is refused while it runs.

The accelerometer and magnetometer want the vehicle on each of its six sides (the mag also
turned about the vertical). On a bench a person does that; here `pose(roll, pitch, yaw)`
(deg; None releases it) asks the simulator over MAVLink to hold the vehicle so (the
disturbance command's pose action, iolib/wire.py) - the procedure itself only reads the
sensors, exactly as it would with a person turning the vehicle.
"""

from __future__ import annotations

import math

from ..commander.result import ACCEPTED, OK, UNSUPPORTED, CommandResult, rejected
from ..sensors import calfit
from ..topics import MAG_BITS

RATE_HZ = 250
GYRO_SAMPLES = 500         # 2 s at rest
GYRO_MAX_STD = 0.05        # rad/s: more spread is motion
STILL_S = 1.3              # PX4 detect_orientation: still this long before a side counts
STILL_RANGE = 1.0          # m/s^2 per axis over the still window
SIDE_SAMPLES = 250         # 1 s of averaging per side
SIDE_TIMEOUT_S = 60.0      # vehicle seconds to find a pending side
MAG_SIDE_S = 4.0           # vehicle seconds of turning on each side
MAG_TURN_STEPS = 12        # headings per side (every 30 deg)
LEVEL_S = 0.5              # PX4 level calibration window
LEVEL_MAX_RANGE_DEG = 0.5
LEVEL_RETRIES = 50
REALIGN_SAMPLES = 50       # 0.2 s after a calibration the attitude estimate starts over
DEVICE_ID_IMU, DEVICE_ID_MAG = 1310988, 197388  # PX4 SITL's simulated IMU and magnetometer


class CalibrationService:
    def __init__(self, fw, pose=None):
        self.fw = fw
        self.pose = pose  # callable(roll_deg, pitch_deg, yaw_deg) / (None,): the simulator holds the vehicle
        self.job = None   # a generator stepped once per new sample
        self.kind = None
        self._last_sample = None
        self._realign_in = 0  # samples until the attitude estimate starts over (the vehicle back at rest)

    @property
    def running(self) -> bool:
        return self.job is not None

    def _say(self, text: str, severity: int = 6) -> None:
        self.fw.event(severity, text)

    # -- the command --------------------------------------------------------------------------
    def command(self, c, t_us: int) -> CommandResult:
        p = [v if math.isfinite(v) else 0.0 for v in (c.param1, c.param2, c.param3, c.param4, c.param5, c.param6,
                                                       getattr(c, "param7", 0.0) if c.get_type() == "COMMAND_LONG"
                                                       else 0.0)]
        ints = [int(round(max(-1e6, min(1e6, v)))) for v in p]
        if not any(ints):  # cancel
            if self.running:
                self._finish(cancelled=True)
            return OK
        if self.fw.bus.vehicle_status.armed:
            return rejected("Calibration denied: vehicle armed")
        if self.running:
            return rejected(f"Calibration denied: {self.kind} calibration in progress")
        if ints[0] == 1:
            kind = "gyro"
        elif ints[1] == 1:
            kind = "mag"
        elif ints[4] == 1:
            kind = "accel"
        elif ints[4] == 2:
            kind = "level"
        else:
            return CommandResult(UNSUPPORTED, "calibration: only gyro, mag, accel and level are supported")
        self.kind = kind
        self.fw.commander.calibrating = True
        self._say(f"[cal] calibration started: 2 {kind}")
        self.job = getattr(self, f"_{kind}")()
        self._step(None)
        return CommandResult(ACCEPTED)

    def _step(self, sample) -> None:
        try:
            self.job.send(sample)
        except StopIteration as done:
            self._finish(failed=done.value)
        except Exception as e:  # noqa: BLE001 - a refused result must not take the vehicle down
            self._finish(failed=f"{type(e).__name__}: {e}")

    # -- the task -------------------------------------------------------------------------------
    def task(self, t_us: int) -> None:
        if self.job is None:
            if self._realign_in:
                self._realign_in -= 1
                if not self._realign_in:
                    self.fw.estimator.realign_attitude()
            return
        bus = self.fw.bus
        if bus.vehicle_status.armed:
            self._finish(failed="vehicle armed")
            return
        s = bus.sensor
        if s is None or s is self._last_sample:
            return
        self._last_sample = s
        self._step(s)

    def _finish(self, failed: str | None = None, cancelled: bool = False) -> None:
        kind = self.kind
        self.job = None
        self.kind = None
        self.fw.commander.calibrating = False
        if self.pose is not None and kind in ("accel", "mag"):
            self.pose(None)
        if not cancelled and not failed or kind in ("accel", "mag"):
            self._realign_in = REALIGN_SAMPLES  # the vehicle settles back on the ground first
        if cancelled:
            self._say("[cal] calibration cancelled", 2)
        elif failed:
            self._say(f"[cal] calibration failed: {failed}", 2)
        else:
            self._say(f"[cal] calibration done: {kind}")

    def _samples(self, n: int, progress=None):
        """Collect n samples (the generator protocol: yield, receive the next sample)."""
        out = []
        while len(out) < n:
            s = yield
            out.append(s)
            if progress is not None:
                progress(len(out))
        return out

    def _progress_every(self, total: int, step_pct: int, fmt: str = "[cal] progress <{}>", base=0, span=100):
        last = [-step_pct]

        def report(k: int) -> None:
            pct = base + span * k // total
            if pct >= last[0] + step_pct:
                last[0] = pct
                self._say(fmt.format(pct))
        return report

    # -- gyro -------------------------------------------------------------------------------------
    def _gyro(self):
        for _ in range(3):
            samples = yield from self._samples(GYRO_SAMPLES, self._progress_every(GYRO_SAMPLES, 10))
            axes = list(zip(*(s.gyro_frd_rad_s for s in samples)))
            means = [sum(a) / len(a) for a in axes]
            stds = [math.sqrt(sum((v - mu) ** 2 for v in a) / len(a)) for a, mu in zip(axes, means)]
            if max(stds) < GYRO_MAX_STD and max(abs(v) for v in means) < 0.5:
                self._set({**{f"CAL_GYRO0_{a}OFF": v for a, v in zip("XYZ", means)}, "CAL_GYRO0_ID": DEVICE_ID_IMU})
                return None
            self._say("[cal] motion, retrying..", 4)
        return "gyro: motion during calibration"

    # -- sides (accel, mag) -------------------------------------------------------------------------
    def _find_side(self, pending: list):
        """Wait until the vehicle rests on one of the pending sides; returns it (or None on a timeout)."""
        self._say("[cal] pending: " + " ".join(pending))
        self._say("[cal] hold vehicle still on a pending side")
        if self.pose is not None:
            roll, pitch = calfit.SIDE_POSE_DEG[pending[0]]
            self.pose(roll, pitch, self._yaw_deg)
        window = int(STILL_S * RATE_HZ)
        recent: list = []
        waited = 0
        while waited < SIDE_TIMEOUT_S * RATE_HZ:
            s = yield
            waited += 1
            recent.append(s.accel_frd_m_s2)
            if len(recent) > window:
                recent.pop(0)
            if len(recent) < window:
                continue
            axes = list(zip(*recent))
            if max(max(a) - min(a) for a in axes) > STILL_RANGE:
                continue
            side = calfit.side_of([sum(a) / len(a) for a in axes])
            if side is None:
                continue
            if side not in pending:
                self._say(f"[cal] {side} side already completed")
                recent.clear()
                continue
            self._say(f"[cal] {side} orientation detected")
            return side
        return None

    def _accel(self):
        self._yaw_deg = math.degrees(self.fw.bus.estimate.yaw_rad)
        means: dict = {}
        while len(means) < len(calfit.SIDES):
            pending = [s for s in calfit.SIDES if s not in means]
            side = yield from self._find_side(pending)
            if side is None:
                return "timeout: no motion"
            samples = yield from self._samples(SIDE_SAMPLES)
            means[side] = [sum(a) / len(a) for a in zip(*(s.accel_frd_m_s2 for s in samples))]
            self._say(f"[cal] {side} side done, rotate to a different side")
            self._say(f"[cal] progress <{100 * len(means) // len(calfit.SIDES)}>")
        off, scale = calfit.accel_offsets_scales(means)
        if max(abs(v) for v in off) > 5.0 or any(not 0.8 < k < 1.2 for k in scale):
            return f"accel: implausible result (offsets {off}, scales {scale})"
        self._set({**{f"CAL_ACC0_{a}OFF": v for a, v in zip("XYZ", off)},
                   **{f"CAL_ACC0_{a}SCALE": v for a, v in zip("XYZ", scale)}, "CAL_ACC0_ID": DEVICE_ID_IMU})
        return None

    def _mag(self):
        self._yaw_deg = math.degrees(self.fw.bus.estimate.yaw_rad)
        mask = int(self.fw.params["CAL_MAG_SIDES"])
        wanted = [s for i, s in enumerate(calfit.SIDES) if mask & (1 << i)]
        done: list = []
        points: list = []
        per_side = int(MAG_SIDE_S * RATE_HZ)
        while len(done) < len(wanted):
            pending = [s for s in wanted if s not in done]
            side = yield from self._find_side(pending)
            if side is None:
                return "timeout: no motion"
            self._say("[cal] Rotate vehicle around the detected orientation")
            roll, pitch = calfit.SIDE_POSE_DEG[side]
            last_pct = -20
            for k in range(per_side):
                if self.pose is not None and k % (per_side // MAG_TURN_STEPS) == 0:
                    step = k // (per_side // MAG_TURN_STEPS)
                    self.pose(roll, pitch, self._yaw_deg + 360.0 * step / MAG_TURN_STEPS)
                s = yield
                if s.fields_updated & MAG_BITS:
                    points.append(s.mag_frd_gauss)
                pct = 100 * (k + 1) // per_side
                if pct >= last_pct + 20:
                    last_pct = pct
                    self._say(f"[cal] {side} side calibration: progress <{pct}>")
            done.append(side)
            self._say(f"[cal] {side} side done, rotate to a different side")
        try:
            off, scale, rms = calfit.mag_ellipsoid(points)
        except ValueError as e:
            return f"mag: {e}"
        if max(abs(v) for v in off) > 2.0 or any(not 0.2 < k < 5.0 for k in scale):
            return f"mag: implausible result (offsets {off}, scales {scale})"
        self._set({**{f"CAL_MAG0_{a}OFF": v for a, v in zip("XYZ", off)},
                   **{f"CAL_MAG0_{a}SCALE": v for a, v in zip("XYZ", scale)},
                   **{f"CAL_MAG0_{a}ODIAG": 0.0 for a in "XYZ"}, "CAL_MAG0_ID": DEVICE_ID_MAG})
        return None

    # -- level horizon ---------------------------------------------------------------------------------
    def _level(self):
        """The tilt the calibrated accelerometer shows at rest (the estimator's attitude follows it;
        this does not wait for the estimator to settle after another calibration)."""
        n = int(LEVEL_S * RATE_HZ)
        p = self.fw.params
        bus = self.fw.bus
        for _ in range(LEVEL_RETRIES):
            rolls, pitches, still = [], [], True
            report = self._progress_every(n, 20)
            for k in range(n):
                yield
                ax, ay, az = bus.sensor_combined.accel_frd_m_s2
                rolls.append(math.atan2(-ay, -az))
                pitches.append(math.atan2(ax, math.sqrt(ay * ay + az * az)))
                still = still and max(abs(w) for w in bus.estimate.rates_frd_rad_s) < 0.1
                report(k + 1)
            # the accelerometer's noise spreads single samples: the mean's spread is what moves
            if still and abs(sum(rolls[:n // 2]) - sum(rolls[n // 2:])) / (n // 2) < math.radians(LEVEL_MAX_RANGE_DEG) \
                    and abs(sum(pitches[:n // 2]) - sum(pitches[n // 2:])) / (n // 2) < math.radians(LEVEL_MAX_RANGE_DEG):
                break
        else:
            return "level: motion during calibration"
        roll, pitch = sum(rolls) / n, sum(pitches) / n
        if abs(roll) > 0.8 or abs(pitch) > 0.8:
            return "level: excess roll angle" if abs(roll) > 0.8 else "level: excess pitch angle"
        x, y = calfit.level_offsets(roll, pitch, (p["SENS_BOARD_X_OFF"], p["SENS_BOARD_Y_OFF"]))
        self._say("[cal] progress <100>")
        self._set({"SENS_BOARD_X_OFF": x, "SENS_BOARD_Y_OFF": y})
        return None

    def _set(self, values: dict) -> None:
        self.fw.params.set_many(values)
