"""The thin end-to-end slice: a mavsdk (native binding) script arms, takes off, lands, disarms."""

import asyncio
import time

import pytest

mavsdk = pytest.importorskip("mavsdk.asyncio")
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402


async def _fly(url: str, alt_m: float):
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as m:
        await m.add_any_connection(url)
        t0 = time.monotonic()
        system = await m.first_autopilot(timeout_s=15.0)
        assert system is not None, "no autopilot discovered"
        tel, act = TelemetryAsync(system), ActionAsync(system)
        async for h in tel.subscribe_health():
            if h.is_armable and h.is_global_position_ok and h.is_home_position_ok:
                break
        armable_s = time.monotonic() - t0
        await act.set_takeoff_altitude(alt_m)
        await act.arm()
        async for armed in tel.subscribe_armed():
            if armed:
                break
        await act.takeoff()
        top = 0.0
        async for p in tel.subscribe_position():
            top = max(top, p.relative_altitude_m)
            if p.relative_altitude_m > alt_m - 0.3:
                break
        async for in_air in tel.subscribe_in_air():
            if in_air:
                break
        await act.land()
        async for armed in tel.subscribe_armed():
            if not armed:
                break
        pos = await tel.position()
        return armable_s, top, pos.relative_altitude_m


def test_mavsdk_native_takeoff_and_land(vehicle_factory):
    v = vehicle_factory(speed=4.0)
    url = f"udpin://0.0.0.0:{14540 + v.instance}"
    armable_s, top, final_alt = asyncio.run(asyncio.wait_for(_fly(url, 4.0), timeout=90))
    print(f"mavsdk connect-to-armable {armable_s:.2f} s (wall, speed 4)")
    assert top > 3.7
    assert abs(final_alt) < 0.5
