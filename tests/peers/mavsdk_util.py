"""What every MAVSDK-Python peer test does: connect as a ground station, wait on a stream."""

from __future__ import annotations

import asyncio


async def connect(port: int, timeout_s: float = 15.0):
    """``(mavsdk, system)`` for the autopilot answering on 127.0.0.1:``port``."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk

    drone = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    await drone.add_any_connection(f"udpout://127.0.0.1:{port}")
    system = await drone.first_autopilot(timeout_s)
    assert system is not None, "no autopilot discovered"
    return drone, system


async def first(gen, pred, timeout_s: float):
    """The first value of the async stream ``gen`` for which ``pred`` holds (bounded wait)."""
    async def inner():
        async for v in gen:
            if pred(v):
                return v
    return await asyncio.wait_for(inner(), timeout_s)
