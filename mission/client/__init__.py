"""Ground-side client: upload, download and clear a vehicle's mission over MAVLink/UDP.

``await upload(host, port, items)``, ``await download(host, port)``, ``await clear(host, port)``,
``await command(host, port, cmd, params)`` — each raises ``ClientError`` with a clear reason.
Imported only by ``quadsitl/cli/mission.py`` (asyncio and pymavlink live here, not in ``mission``).
"""

from __future__ import annotations

from collections.abc import Callable

from mission.client.protocol import Clear, Command, Download, Transfer, Upload
from mission.client.udp import ClientError, MavClient
from mission.mavlink_items import MissionItem

Progress = Callable[[int, int], None] | None


async def _run(host: str, port: int, make: Callable[[tuple[int, int]], Transfer], timeout_s: float,
               progress: Progress, signing_key: bytes | None = None) -> Transfer:
    async with MavClient(host, port, signing_key=signing_key) as client:
        target = await client.wait_vehicle(min(timeout_s, 5.0))
        transfer = await client.run(make(target), timeout_s, progress)
        if not transfer.ok:
            raise ClientError(transfer.error or "transfer failed")
        return transfer


async def upload(host: str, port: int, items: tuple[MissionItem, ...], *, timeout_s: float = 20.0,
                 progress: Progress = None, signing_key: bytes | None = None) -> None:
    await _run(host, port, lambda t: Upload(target=t, items=tuple(items)), timeout_s, progress, signing_key)


async def download(host: str, port: int, *, timeout_s: float = 20.0, progress: Progress = None,
                   signing_key: bytes | None = None) -> tuple[MissionItem, ...]:
    tr = await _run(host, port, lambda t: Download(target=t), timeout_s, progress, signing_key)
    assert isinstance(tr, Download)  # what make built
    return tuple(tr.items)


async def clear(host: str, port: int, *, timeout_s: float = 10.0, signing_key: bytes | None = None) -> None:
    await _run(host, port, lambda t: Clear(target=t), timeout_s, None, signing_key)


async def command(host: str, port: int, cmd: int, params: tuple[float, ...] = (), *, timeout_s: float = 10.0,
                  signing_key: bytes | None = None) -> None:
    await _run(host, port, lambda t: Command(target=t, command=cmd, params=tuple(params)), timeout_s, None,
               signing_key)


__all__ = ["ClientError", "MavClient", "clear", "command", "download", "upload"]
