"""UDP endpoint with PX4 SITL's port layout — the only asyncio module of the link.

Instance *i* binds ``18570+i`` (GCS link) and ``14580+i`` (API link). From boot it sends to
the boot targets (by default 127.0.0.1:14550 on the GCS link and 127.0.0.1:``14540+i`` on
the API link, where QGroundControl and ``udpin`` clients listen), and it adds every peer that
sends a datagram to a bound port; a peer silent for ``peer_timeout_s`` (wall clock) is
dropped. Everything the vehicle says goes to every target of every link.

Received datagrams are queued per peer (bounded: a flood is counted and dropped, never
allowed to grow memory or starve the control loop) and drained round-robin across peers
between simulation chunks (``drain``), so one peer flooding the port delays nobody else.
"""

from __future__ import annotations

import asyncio
import collections
from collections.abc import Callable
from dataclasses import dataclass, field

Addr = tuple[str, int]

GCS_PORT_BASE = 18570
API_PORT_BASE = 14580
QGC_PORT = 14550
API_TARGET_BASE = 14540


def px4_ports(instance: int) -> tuple[int, int]:
    return GCS_PORT_BASE + instance, API_PORT_BASE + instance


def px4_boot_targets(instance: int, host: str = "127.0.0.1") -> tuple[tuple[Addr, ...], tuple[Addr, ...]]:
    return ((host, QGC_PORT),), ((host, API_TARGET_BASE + instance),)


@dataclass
class _Link:
    name: str
    port: int
    boot_targets: tuple[Addr, ...]
    transport: asyncio.DatagramTransport | None = None
    peers: dict[Addr, float] = field(default_factory=dict)  # address → last heard (loop time)


class _Protocol(asyncio.DatagramProtocol):
    def __init__(self, endpoint: UdpEndpoint, link: _Link) -> None:
        self.endpoint = endpoint
        self.link = link

    def datagram_received(self, data: bytes, addr: Addr) -> None:
        self.endpoint._received(self.link, data, addr)

    def error_received(self, exc: Exception) -> None:
        self.endpoint.send_errors += 1  # e.g. ICMP port unreachable from a boot target


class UdpEndpoint:
    def __init__(
        self,
        bind_host: str,
        links: list[tuple[str, int, tuple[Addr, ...]]],
        *,
        peer_timeout_s: float = 10.0,
        queue_limit: int = 1024,  # per peer
    ) -> None:
        self.bind_host = bind_host
        self.links = [_Link(name, port, tuple(targets)) for name, port, targets in links]
        self.peer_timeout_s = peer_timeout_s
        self.queues: dict[tuple[str, Addr], collections.deque[bytes]] = {}
        self.queue_limit = queue_limit
        self.overflow = 0
        self.send_errors = 0
        self.datagrams_in = 0
        self.datagrams_out = 0
        self.new_peers: list[tuple[str, Addr]] = []
        self.on_datagram: Callable[[], None] | None = None  # wakes the daemon's loop
        self._loop: asyncio.AbstractEventLoop | None = None

    async def start(self) -> None:
        self._loop = asyncio.get_running_loop()
        for link in self.links:
            transport, _ = await self._loop.create_datagram_endpoint(
                lambda link=link: _Protocol(self, link), local_addr=(self.bind_host, link.port)
            )
            link.transport = transport  # type: ignore[assignment]

    def close(self) -> None:
        for link in self.links:
            if link.transport is not None:
                link.transport.close()
                link.transport = None

    # ---------------------------------------------------------------- receive
    def _received(self, link: _Link, data: bytes, addr: Addr) -> None:
        self.datagrams_in += 1
        now = self._loop.time() if self._loop else 0.0
        if addr not in link.peers:
            self.new_peers.append((link.name, addr))
        link.peers[addr] = now
        q = self.queues.get((link.name, addr))
        if q is None:
            q = self.queues[(link.name, addr)] = collections.deque()
        if len(q) >= self.queue_limit:
            self.overflow += 1
            return
        q.append(data)
        if self.on_datagram is not None:
            self.on_datagram()

    def pending(self) -> bool:
        return bool(self.queues)

    def drain(self, limit: int) -> list[tuple[bytes, Addr, str]]:
        """Up to ``limit`` datagrams, one per peer in turn."""
        out: list[tuple[bytes, Addr, str]] = []
        queues = self.queues
        while queues and len(out) < limit:
            for key in list(queues):
                q = queues[key]
                out.append((q.popleft(), key[1], key[0]))
                if not q:
                    del queues[key]
                if len(out) >= limit:
                    break
        return out

    # ---------------------------------------------------------------- send
    def expire_peers(self) -> list[tuple[str, Addr]]:
        now = self._loop.time() if self._loop else 0.0
        gone = []
        for link in self.links:
            for addr, seen in list(link.peers.items()):
                if now - seen > self.peer_timeout_s:
                    del link.peers[addr]
                    gone.append((link.name, addr))
        return gone

    def targets(self, link: _Link) -> list[Addr]:
        seen = dict.fromkeys(link.boot_targets)
        for addr in link.peers:
            seen.setdefault(addr)
        return list(seen)

    def send(self, datagrams: list[bytes]) -> None:
        if not datagrams:
            return
        for link in self.links:
            tr = link.transport
            if tr is None:
                continue
            for addr in self.targets(link):
                for d in datagrams:
                    try:
                        tr.sendto(d, addr)
                    except OSError:
                        self.send_errors += 1
                self.datagrams_out += len(datagrams)
