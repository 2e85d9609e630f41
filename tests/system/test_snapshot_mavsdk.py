"""A real mavsdk client (native binding) keeps working across a restore: connected to a landed,
disarmed vehicle, it sees the restored one armed and in the air at once, lands it and sees it disarm."""

import asyncio

import pytest

mavsdk = pytest.importorskip("mavsdk.asyncio")
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402

from fcuemu.tools.vehicle import SimVehicle, m  # noqa: E402


async def _now(getter, condition, timeout_s: float):
    """Poll a telemetry value until it satisfies `condition` (a paused vehicle streams nothing new)."""
    async def wait():
        while True:
            value = await getter()
            if condition(value):
                return value
            await asyncio.sleep(0.05)
    return await asyncio.wait_for(wait(), timeout_s)


async def _first(stream, condition, timeout_s: float):
    async def wait():
        async for value in stream:
            if condition(value):
                return value
    return await asyncio.wait_for(wait(), timeout_s)


async def _across_restore(v: SimVehicle, snapshot: str):
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as sdk:
        await sdk.add_any_connection(f"udpin://0.0.0.0:{14540 + v.running.instance}")
        system = await sdk.first_autopilot(timeout_s=15.0)
        assert system is not None
        tel, act = TelemetryAsync(system), ActionAsync(system)
        await _first(tel.subscribe_armed(), lambda armed: not armed, 10)
        await _first(tel.subscribe_position(), lambda p: p.relative_altitude_m < 0.5, 10)
        await asyncio.to_thread(v.restore, snapshot)  # paused, in the air: the restore sends its state
        await _now(tel.armed, lambda armed: armed, 10)
        await _now(tel.in_air, lambda in_air: in_air, 10)
        alt = await _now(tel.position, lambda p: p.relative_altitude_m > 1.5, 10)
        await asyncio.to_thread(v.resume)
        await act.land()
        await _first(tel.subscribe_armed(), lambda armed: not armed, 60)
        landed = await tel.position()
        return alt.relative_altitude_m, landed.relative_altitude_m


def test_mavsdk_keeps_working_across_a_restore(tmp_path):
    with SimVehicle(seed=2, peer_timeout_s=5.0) as v:
        v.run_for(1.0)
        assert v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1) == m.MAV_RESULT_ACCEPTED
        assert v.command(m.MAV_CMD_NAV_TAKEOFF) == m.MAV_RESULT_ACCEPTED
        v.run_until(lambda v: v.estimate()["alt_m"] > 2.0, timeout_s=20)
        snapshot = v.snapshot(str(tmp_path / "up.snap"))
        assert v.command(m.MAV_CMD_NAV_LAND) == m.MAV_RESULT_ACCEPTED
        v.run_until(lambda v: not v.status()["armed"], timeout_s=30)
        v.set_speed(2.0)
        v.resume()
        alt, final = asyncio.run(asyncio.wait_for(_across_restore(v, snapshot), timeout=120))
    assert alt > 1.5 and abs(final) < 0.5
