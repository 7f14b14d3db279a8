"""The ground-side MAVLink client over UDP (asyncio datagrams; pymavlink's codec, not mavutil).

``MavClient`` sends from an ephemeral port to the vehicle's address (PX4's API link is
127.0.0.1:14580+i; the vehicle admits a peer once it has sent a HEARTBEAT), heartbeats as a GCS
once a second, finds the vehicle by its first HEARTBEAT from component 1, and runs ``protocol``
transfers, giving up after ``timeout_s`` without progress. Malformed datagrams are ignored.
With ``signing_key`` (32 bytes) everything it sends is MAVLink 2 signed and only frames signed
with the key are read (pymavlink's signing).
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mav

from mission.client.protocol import Transfer

GCS_SYSID = 254
GCS_COMPID = mav.MAV_COMP_ID_MISSIONPLANNER  # 190
SIGNING_EPOCH_UNIX_S = 1_420_070_400  # MAVLink signing timestamps: 10 µs units since 2015-01-01


class ClientError(RuntimeError):
    """The vehicle could not be reached, or a transfer failed; the message says which."""


class _Proto(asyncio.DatagramProtocol):
    def __init__(self, client: MavClient) -> None:
        self.client = client

    def datagram_received(self, data: bytes, addr) -> None:
        self.client._receive(data)

    def error_received(self, exc: Exception) -> None:  # e.g. ICMP port unreachable
        self.client.socket_errors += 1


class MavClient:
    def __init__(self, host: str, port: int, *, sysid: int = GCS_SYSID, compid: int = GCS_COMPID,
                 signing_key: bytes | None = None) -> None:
        self.addr = (host, port)
        self.source = (sysid, compid)
        self.mav = mav.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        if signing_key is not None:
            import time

            sig = self.mav.signing
            sig.secret_key = bytes(signing_key)
            sig.sign_outgoing = True
            sig.link_id = 0
            sig.timestamp = max(0, int((time.time() - SIGNING_EPOCH_UNIX_S) * 100_000))
        self.transport: asyncio.DatagramTransport | None = None
        self.target: tuple[int, int] | None = None
        self.socket_errors = 0
        self.bad_datagrams = 0
        self._vehicle_seen = asyncio.Event()
        self._inbox: asyncio.Queue = asyncio.Queue(maxsize=10000)
        self._hb_task: asyncio.Task | None = None

    async def __aenter__(self) -> MavClient:
        loop = asyncio.get_running_loop()
        self.transport, _ = await loop.create_datagram_endpoint(lambda: _Proto(self), remote_addr=self.addr)
        self._hb_task = asyncio.create_task(self._heartbeats())
        return self

    async def __aexit__(self, *exc) -> None:
        if self._hb_task is not None:
            self._hb_task.cancel()
            try:
                await self._hb_task
            except asyncio.CancelledError:
                pass
        if self.transport is not None:
            self.transport.close()

    def send(self, msgs: list) -> None:
        for m in msgs:
            if self.transport is not None:
                self.transport.sendto(m.pack(self.mav))

    async def _heartbeats(self) -> None:
        hb = mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, mav.MAV_STATE_ACTIVE, 3)
        while True:
            self.send([hb])
            await asyncio.sleep(1.0)

    def _receive(self, data: bytes) -> None:
        try:
            msgs = self.mav.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - a malformed datagram must never stop the client
            self.bad_datagrams += 1
            self.mav.buf = bytearray()
            self.mav.buf_index = 0
            return
        for m in msgs:
            if m.get_type() == "BAD_DATA":
                continue
            if m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1 and self.target is None \
                    and m.type not in (mav.MAV_TYPE_GCS, mav.MAV_TYPE_ONBOARD_CONTROLLER):
                self.target = (m.get_srcSystem(), 1)
                self._vehicle_seen.set()
            if self._inbox.full():
                self._inbox.get_nowait()
            self._inbox.put_nowait(m)

    async def wait_vehicle(self, timeout_s: float) -> tuple[int, int]:
        try:
            await asyncio.wait_for(self._vehicle_seen.wait(), timeout_s)
        except TimeoutError:
            raise ClientError(f"no vehicle heartbeat from udp {self.addr[0]}:{self.addr[1]} within {timeout_s:g} s") from None
        assert self.target is not None
        return self.target

    async def run(self, transfer: Transfer, timeout_s: float,
                  on_progress: Callable[[int, int], None] | None = None) -> Transfer:
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout_s
        while not self._inbox.empty():  # stale traffic from before the transfer
            self._inbox.get_nowait()
        transfer.source = self.source
        self.send(transfer.start(loop.time()))
        last = None
        while not transfer.done:
            now = loop.time()
            if now > deadline:
                raise ClientError(f"no progress for {timeout_s:g} s ({transfer.describe()})")
            try:
                msg = await asyncio.wait_for(self._inbox.get(), min(0.05, max(deadline - now, 0.001)))
                self.send(transfer.on_message(msg, loop.time()))
            except TimeoutError:
                pass
            self.send(transfer.on_tick(loop.time()))
            if transfer.progress != last:
                last = transfer.progress
                deadline = loop.time() + timeout_s  # the bound is on silence, not on size
                if on_progress is not None:
                    on_progress(*last)
        return transfer
