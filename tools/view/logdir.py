"""Sources on disk: a `--log-dir` of `fcuemu sitl` / `fcuemu pil`, or a MAVLink .tlog.

A log dir holds the firmware's step log (fcu_steps.bin: estimate, setpoints, motor commands at
250 Hz), the plant's (sim_states.bin: ground truth, rotor speeds) and fcu.tlog (the MAVLink
telemetry, in vehicle time): the step logs give the vehicle and its setpoints, the tlog what
only it carries (home, mission and fence items, battery, status texts). A lone .tlog (ours,
PX4's, a ground station's) is read through the same MAVLink decoder as a live link. A reader
for another format returns a `Flight` too, and `load` picks it by the path.
"""

from __future__ import annotations

import os

import numpy as np

from fcuemu.iolib.steplog import read as read_steplog

from .flight import GENERIC_QUAD_X, Flight, Rotor, Series, ViewInputError
from .mavdecode import TelemetryDecoder

FCU_STEPS, SIM_STATES, TLOG = "fcu_steps.bin", "sim_states.bin", "fcu.tlog"


def load(path: str) -> Flight:
    """The flight at `path` (a log dir or a .tlog), or ViewInputError saying what is wrong."""
    if os.path.isdir(path):
        return load_dir(path)
    if os.path.isfile(path):
        if path.endswith(".tlog"):
            return load_tlog(path)
        raise ViewInputError(f"{path}: not a log dir or a .tlog file")
    raise ViewInputError(f"{path}: no such file or directory")


def load_dir(path: str) -> Flight:
    names = [n for n in (FCU_STEPS, SIM_STATES, TLOG) if os.path.isfile(os.path.join(path, n))]
    if not names:
        raise ViewInputError(f"{path}: no {FCU_STEPS}, {SIM_STATES} or {TLOG} in it "
                             "(a --log-dir of fcuemu sitl or pil holds them)")
    fcu = _steplog(path, FCU_STEPS) if FCU_STEPS in names else None
    sim = _steplog(path, SIM_STATES) if SIM_STATES in names else None
    flight = load_tlog(os.path.join(path, TLOG), need_vehicle=fcu is None and sim is None) \
        if TLOG in names else Flight()
    return add_steplogs(flight, sim, fcu, path)


def add_steplogs(flight: Flight, sim, fcu, source: str) -> Flight:
    """The step logs' series (read by iolib.steplog, or a run's columns) added to a flight."""
    flight.source = source
    if fcu is not None:
        flight.series.update(fcu_series(fcu))
    if sim is not None:
        flight.series.update(sim_series(sim, fcu is None))
        home = getattr(sim, "meta", {}).get("home")
        if flight.home_lla is None and home:
            flight.home_lla, flight.home_ned_m = tuple(home), (0.0, 0.0, 0.0)
    meta = getattr(sim, "meta", None) or getattr(fcu, "meta", None) or {}
    flight.airframe = meta.get("airframe")
    flight.rotors = rotors_of(flight.airframe)
    return flight


def _steplog(directory: str, name: str):
    p = os.path.join(directory, name)
    try:
        data = read_steplog(p)
    except (OSError, ValueError, KeyError) as e:  # json errors are ValueErrors
        raise ViewInputError(f"{p}: unreadable step log ({e})") from None
    if not len(data.get("t_us", ())):
        raise ViewInputError(f"{p}: no rows in it")
    return data


def _stack(d, *cols) -> np.ndarray:
    return np.stack([d[c] for c in cols], axis=1)


def fcu_series(d) -> dict:
    """Series from the firmware's step log columns (fcu.core.Firmware.LOG_COLUMNS)."""
    t = d["t_us"] / 1e6
    out = {"pos_ned_m": _stack(d, "x", "y", "z"), "vel_ned_m_s": _stack(d, "vx", "vy", "vz"),
           "q_wxyz": _stack(d, "qw", "qx", "qy", "qz"), "rates_frd_rad_s": _stack(d, "p", "q", "r"),
           "pos_sp_ned_m": _stack(d, "sp_x", "sp_y", "sp_z"),
           "q_sp_wxyz": _stack(d, "att_qw", "att_qx", "att_qy", "att_qz"),
           "rates_sp_frd_rad_s": _stack(d, "rate_sp_p", "rate_sp_q", "rate_sp_r"),
           "rotor_cmd": _stack(d, "u1", "u2", "u3", "u4"), "armed": d["armed"]}
    return {k: Series(t, v) for k, v in out.items()}


def sim_series(d, as_vehicle: bool) -> dict:
    """Series from the plant's step log (sim.hilwire.STATE_LOG_COLUMNS): truth and rotor speeds."""
    t = d["t_us"] / 1e6
    pos, q = _stack(d, "x", "y", "z"), _stack(d, "qw", "qx", "qy", "qz")
    out = {"pos_true_ned_m": Series(t, pos), "q_true_wxyz": Series(t, q),
           "rotor_rad_s": Series(t, _stack(d, "w1", "w2", "w3", "w4"))}
    if as_vehicle:  # no firmware log: show the plant's state as the vehicle
        out.update({"pos_ned_m": Series(t, pos), "q_wxyz": Series(t, q),
                    "rates_frd_rad_s": Series(t, _stack(d, "p", "q", "r")), "armed": Series(t, d["armed"])})
    return out


def load_tlog(path: str, need_vehicle: bool = True) -> Flight:
    from pymavlink import mavutil

    try:
        conn = mavutil.mavlink_connection(path, dialect="common", robust_parsing=True)
    except OSError as e:
        raise ViewInputError(f"{path}: cannot open ({e.strerror})") from None
    decoder = TelemetryDecoder()
    try:
        while True:
            msg = conn.recv_match()
            if msg is None:
                break
            if msg.get_type() != "BAD_DATA":
                decoder.handle(msg)
    finally:
        conn.close()
    flight = decoder.flight(path)
    if need_vehicle and not flight.has("pos_ned_m"):
        raise ViewInputError(f"{path}: no LOCAL_POSITION_NED from an autopilot in it")
    return flight


def rotors_of(airframe: str | None) -> tuple:
    """The rotor layout of a stock (or .toml) airframe of the plant; a generic quad X otherwise."""
    if not airframe:
        return GENERIC_QUAD_X
    from fcuemu.sim.airframe import load_airframe

    try:
        a = load_airframe(airframe)
    except (OSError, ValueError):
        return GENERIC_QUAD_X
    return tuple(Rotor(r.x_m, r.y_m, r.spin) for r in a.rotors)
