"""Log dirs written the way the fcu and the sim write them (iolib step logs, a pymavlink tlog),
for a flight given as functions of time: the viewer's tests read these through its own readers."""

from __future__ import annotations

import math
import os

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from fcuemu.fcu.core import Firmware
from fcuemu.iolib.steplog import StepLog
from fcuemu.iolib.tlog import TlogWriter
from fcuemu.sim.hilwire import STATE_LOG_COLUMNS

HOME = (47.397742, 8.545594, 488.0)
EARTH_R = 6378137.0


def ll_e7(n_m: float, e_m: float) -> tuple[int, int]:
    lat = HOME[0] + math.degrees(n_m / EARTH_R)
    lon = HOME[1] + math.degrees(e_m / (EARTH_R * math.cos(math.radians(HOME[0]))))
    return int(round(lat * 1e7)), int(round(lon * 1e7))


def north_then_east(t: float) -> tuple:
    """Climb to 5 m and go 10 m north in the first 10 s, then 10 m east."""
    n = min(t, 10.0)
    e = min(max(t - 10.0, 0.0), 10.0)
    d = -min(t, 5.0)
    return n, e, d


def _quat(yaw: float) -> tuple:
    return math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)


def write_log_dir(path: str, duration_s: float = 20.0, track=north_then_east, mission=True, fence=True) -> str:
    os.makedirs(path, exist_ok=True)
    fcu = StepLog(os.path.join(path, "fcu_steps.bin"), Firmware.LOG_COLUMNS, {"airframe": "luukkonen"})
    sim = StepLog(os.path.join(path, "sim_states.bin"), STATE_LOG_COLUMNS, {"airframe": "luukkonen",
                                                                              "home": list(HOME)})
    tlog = TlogWriter(os.path.join(path, "fcu.tlog"))
    vehicle = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    client = mavlink.MAVLink(None, srcSystem=250, srcComponent=191)

    def out(mav, msg, t_s):
        tlog.write(msg.pack(mav), int(1.7e15 + t_s * 1e6))

    out(vehicle, mavlink.MAVLink_home_position_message(*ll_e7(0, 0), int(HOME[2] * 1000), 0, 0, 0, [1, 0, 0, 0],
                                                       0, 0, 0, 0), 0.0)
    if mission:
        items = [(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 5.0), (mavlink.MAV_CMD_NAV_WAYPOINT, *ll_e7(10, 0), 5.0),
                 (mavlink.MAV_CMD_NAV_WAYPOINT, *ll_e7(10, 10), 5.0), (mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0)]
        out(client, mavlink.MAVLink_mission_count_message(1, 1, len(items), 0), 0.0)
        for seq, (cmd, x, y, z) in enumerate(items):
            out(client, mavlink.MAVLink_mission_item_int_message(1, 1, seq, 6, cmd, 0, 1, 0, 0, 0, math.nan,
                                                                 x, y, z, 0), 0.0)
        out(vehicle, mavlink.MAVLink_mission_ack_message(250, 191, 0, 0), 0.0)
    if fence:
        corners = [ll_e7(-5, -5), ll_e7(15, -5), ll_e7(15, 15), ll_e7(-5, 15)]
        out(client, mavlink.MAVLink_mission_count_message(1, 1, 4, 1), 0.0)
        for seq, (x, y) in enumerate(corners):
            out(client, mavlink.MAVLink_mission_item_int_message(1, 1, seq, 3, 5001, 0, 1, 4, 0, 0, 0, x, y, 0, 1), 0.0)
        out(vehicle, mavlink.MAVLink_mission_ack_message(250, 191, 0, 1), 0.0)
    nf = len(Firmware.LOG_COLUMNS)
    ns = len(STATE_LOG_COLUMNS)
    fi = {c: i for i, c in enumerate(Firmware.LOG_COLUMNS)}
    si = {c: i for i, c in enumerate(STATE_LOG_COLUMNS)}
    for k in range(int(duration_s * 250) + 1):
        t = k * 0.004
        n, e, d = track(t)
        yaw = 0.0 if t < 10 else math.pi / 2
        q = _quat(yaw)
        row = np.zeros(nf)
        row[fi["t_us"]] = k * 4000
        row[[fi["x"], fi["y"], fi["z"]]] = n, e, d
        row[[fi["qw"], fi["qx"], fi["qy"], fi["qz"]]] = q
        row[[fi["sp_x"], fi["sp_y"], fi["sp_z"]]] = track(t + 1.0)
        row[[fi["att_qw"], fi["att_qx"], fi["att_qy"], fi["att_qz"]]] = q
        row[[fi["u1"], fi["u2"], fi["u3"], fi["u4"]]] = 0.5
        row[fi["armed"]] = 1.0
        fcu.write(row)
        srow = np.zeros(ns)
        srow[si["t_us"]] = k * 4000
        srow[[si["x"], si["y"], si["z"]]] = n, e, d
        srow[[si["qw"], si["qx"], si["qy"], si["qz"]]] = q
        srow[[si["w1"], si["w2"], si["w3"], si["w4"]]] = 620.0
        sim.write(srow)
        if k % 250 == 0:
            out(vehicle, mavlink.MAVLink_heartbeat_message(2, 12, 128 | 1, 0, 4, 3), t)
            out(vehicle, mavlink.MAVLink_attitude_quaternion_message(k * 4, *q, 0, 0, 0, [0, 0, 0, 0]), t)
            mv = [int(12600 - 10 * t)] + [65535] * 9
            out(vehicle, mavlink.MAVLink_battery_status_message(0, 1, 1, 2500, mv, 300, 0, -1, int(100 - t)), t)
            if k == 250:
                out(vehicle, mavlink.MAVLink_statustext_message(6, b"Takeoff detected"), t)
    fcu.close()
    sim.close()
    tlog.close()
    return path
