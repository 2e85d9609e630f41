#!/usr/bin/env python3
"""Read the telemetry a PX4 vehicle streams, without flying (mavsdk-grpc binding).

    python examples/grpc/telemetry.py [URL]   # default udpin://0.0.0.0:14540

The same checks as examples/native/telemetry.py. Exits 0 on success, 1 on failure.
"""

import asyncio
import sys
import time

from mavsdk_grpc.telemetry import FixType, LandedState

from free_port_server import connected_system

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
TIMEOUT_S = 60.0


async def first(gen):
    async for value in gen:
        return value


async def run() -> None:
    t0 = time.monotonic()
    print(f"waiting for a vehicle on {URL} ...", flush=True)
    async with connected_system(URL) as drone:
        tel = drone.telemetry
        async for health in tel.health():
            if health.is_armable:
                break
        print(f"connect-to-armable {time.monotonic() - t0:.2f} s", flush=True)
        print(f"health: {health}", flush=True)
        pos = await first(tel.position())
        print(f"position: lat {pos.latitude_deg:.7f} lon {pos.longitude_deg:.7f} "
              f"amsl {pos.absolute_altitude_m:.1f} m rel {pos.relative_altitude_m:.2f} m", flush=True)
        home = await first(tel.home())
        print(f"home: lat {home.latitude_deg:.7f} lon {home.longitude_deg:.7f} amsl {home.absolute_altitude_m:.1f} m",
              flush=True)
        att = await first(tel.attitude_euler())
        print(f"attitude: roll {att.roll_deg:.1f} pitch {att.pitch_deg:.1f} yaw {att.yaw_deg:.1f} deg", flush=True)
        q = await first(tel.attitude_quaternion())
        print(f"quaternion: w {q.w:.3f} x {q.x:.3f} y {q.y:.3f} z {q.z:.3f}", flush=True)
        vel = await first(tel.velocity_ned())
        print(f"velocity NED: {vel.north_m_s:.2f} {vel.east_m_s:.2f} {vel.down_m_s:.2f} m/s", flush=True)
        pv = await first(tel.position_velocity_ned())
        print(f"local position NED: {pv.position.north_m:.2f} {pv.position.east_m:.2f} {pv.position.down_m:.2f} m",
              flush=True)
        gps = await first(tel.gps_info())
        print(f"gps: {gps.num_satellites} satellites, fix {gps.fix_type}", flush=True)
        bat = await first(tel.battery())
        print(f"battery: {bat.voltage_v:.2f} V, {bat.remaining_percent:.0f} %", flush=True)
        mode = await first(tel.flight_mode())
        print(f"flight mode: {mode}", flush=True)
        landed = await first(tel.landed_state())
        armed = await first(tel.armed())
        in_air = await first(tel.in_air())
        print(f"landed state: {landed}; armed {armed}; in air {in_air}", flush=True)
        unix = await first(tel.unix_epoch_time())
        print(f"vehicle unix time: {unix} us", flush=True)
        imu = await first(tel.imu())
        a = imu.acceleration_frd
        print(f"imu accel FRD: {a.forward_m_s2:.2f} {a.right_m_s2:.2f} {a.down_m_s2:.2f} m/s^2", flush=True)

        problems = []
        if abs(pos.relative_altitude_m) > 1.0:
            problems.append("relative altitude not near 0 on the ground")
        if abs(pos.latitude_deg - home.latitude_deg) > 1e-4 or abs(pos.longitude_deg - home.longitude_deg) > 1e-4:
            problems.append("position not at home")
        if gps.fix_type not in (FixType.FIX_3D, FixType.FIX_DGPS, FixType.RTK_FLOAT, FixType.RTK_FIXED) \
                or gps.num_satellites < 6:
            problems.append("no 3D GPS fix")
        if not 0 < bat.remaining_percent <= 100 or bat.voltage_v < 5:
            problems.append("battery implausible")
        if landed != LandedState.ON_GROUND:
            problems.append(f"landed state {landed}")
        if not (-11.0 < a.down_m_s2 < -8.5):
            problems.append(f"accelerometer z {a.down_m_s2:.2f} not about -g at rest")
        if unix < 1_000_000_000_000_000:
            problems.append("unix time not set")
        if problems:
            raise RuntimeError("; ".join(problems))


def main() -> int:
    try:
        asyncio.run(asyncio.wait_for(run(), TIMEOUT_S))
    except Exception as e:  # noqa: BLE001 - an example reports any failure and exits non-zero
        print(f"FAILED: {type(e).__name__}: {e}", flush=True)
        return 1
    print("OK", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
