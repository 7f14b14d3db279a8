"""UDP endpoint with PX4 SITL's port layout — the only asyncio module of the link.

Instance *i* binds ``18570+i`` (GCS link) and ``14580+i`` (API link). From boot it sends to
the boot targets (by default 127.0.0.1:14550 on the GCS link and 127.0.0.1:``14540+i`` on
the API link, where QGroundControl and ``udpin`` clients listen). Everything the vehicle says
goes to every boot target and every admitted peer of every link.

Peers, and why nobody can use the vehicle as an amplifier (a spoofed source address makes the
"peer" a third party):

- A datagram larger than ``max_datagram`` (a few MAVLink frames) is dropped before decoding.
- A source becomes a peer only when the daemon, having decoded its datagram, reports a frame
  with a valid CRC (``heard``); anything else leaves no state and gets nothing back.
- A peer is *pending* until it sends a HEARTBEAT (or a frame signed with the vehicle's key):
  it is sent only what its own datagrams paid for — each valid datagram earns its size in
  bytes of credit (capped at ``credit_cap``) and each datagram sent spends it — so no datagram
  brings back more than its own size before its source is admitted.
- The peer table holds at most ``max_peers`` per link; a new peer evicts the one heard least
  recently among the pending ones, else among the admitted, and a peer that signed with the
  vehicle's key only when every peer did (a flood of new sources cannot push a signed ground
  station out). A peer silent for ``peer_timeout_s`` (wall clock) is dropped.

Received datagrams are queued per source (bounded per source and in total: a flood is counted
and dropped, never allowed to grow memory or starve the control loop) and drained round-robin
across sources between simulation chunks (``drain``), so one source flooding the port delays
nobody else.

Sent frames are joined into datagrams of up to ``MAX_SEND_DATAGRAM`` bytes (what one chunk of
simulated time says goes out in a few sendto calls, not one per message, as PX4 batches its
UDP output); a pending peer still gets one frame per datagram, within its credit. Sending
never waits: what a transport cannot pass on queues in it only up to ``send_buffer_limit``
bytes, beyond which datagrams are dropped and counted (``send_dropped``).
"""

from __future__ import annotations

import asyncio
import collections
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

Addr = tuple[str, int]

GCS_PORT_BASE = 18570
API_PORT_BASE = 14580
QGC_PORT = 14550
API_TARGET_BASE = 14540
MAX_DATAGRAM = 1024  # bytes: 3 of the largest MAVLink 2 frames (280 bytes, signed)
MAX_SEND_DATAGRAM = 1400  # bytes of frames joined into one datagram sent (under an Ethernet MTU)
SEND_BUFFER_LIMIT = 256 * 1024  # bytes a transport may hold unsent before datagrams are dropped


def px4_ports(instance: int) -> tuple[int, int]:
    return GCS_PORT_BASE + instance, API_PORT_BASE + instance


def px4_boot_targets(instance: int, host: str = "127.0.0.1") -> tuple[tuple[Addr, ...], tuple[Addr, ...]]:
    return ((host, QGC_PORT),), ((host, API_TARGET_BASE + instance),)


@dataclass(slots=True)
class Peer:
    last_heard: float  # loop time
    admitted: bool = False
    trusted: bool = False  # it sent a frame signed with the vehicle's key
    credit: int = 0  # bytes it may still be sent while pending


@dataclass
class _Link:
    name: str
    port: int
    boot_targets: tuple[Addr, ...]
    transport: asyncio.DatagramTransport | None = None
    peers: dict[Addr, Peer] = field(default_factory=dict)  # least recently heard first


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
        queue_limit: int = 1024,  # per source
        total_queue_limit: int = 4096,
        max_peers: int = 32,  # per link
        max_datagram: int = MAX_DATAGRAM,
        credit_cap: int = 1024,
        send_buffer_limit: int = SEND_BUFFER_LIMIT,
    ) -> None:
        self.bind_host = bind_host
        self.links = [_Link(name, port, tuple(targets)) for name, port, targets in links]
        self._by_name = {link.name: link for link in self.links}
        self.peer_timeout_s = peer_timeout_s
        self.queues: dict[tuple[str, Addr], collections.deque[bytes]] = {}
        self.queue_limit = queue_limit
        self.total_queue_limit = total_queue_limit
        self.queued = 0
        self.max_peers = max_peers
        self.max_datagram = max_datagram
        self.credit_cap = credit_cap
        self.oversized = 0
        self.withheld = 0  # datagrams not sent to a pending peer (no credit left)
        self.evicted = 0
        self.overflow = 0
        self.send_errors = 0
        self.send_buffer_limit = send_buffer_limit
        self.send_dropped = 0  # datagrams dropped because a transport's send buffer was full
        self.datagrams_in = 0
        self.datagrams_out = 0
        self.new_peers: list[tuple[str, Addr]] = []
        self.on_datagram: Callable[[], None] | None = None  # wakes the daemon's loop
        self._loop: asyncio.AbstractEventLoop | None = None

    async def start(self) -> None:
        self._loop = asyncio.get_running_loop()
        for link in self.links:
            transport, _ = await self._loop.create_datagram_endpoint(
                partial(_Protocol, self, link), local_addr=(self.bind_host, link.port)
            )
            link.transport = transport

    def close(self) -> None:
        for link in self.links:
            if link.transport is not None:
                link.transport.close()
                link.transport = None

    # ---------------------------------------------------------------- receive
    def _received(self, link: _Link, data: bytes, addr: Addr) -> None:
        self.datagrams_in += 1
        if len(data) > self.max_datagram:
            self.oversized += 1
            return
        key = (link.name, addr)
        q = self.queues.get(key)
        if q is None:
            q = self.queues[key] = collections.deque()
        if len(q) >= self.queue_limit or self.queued >= self.total_queue_limit:
            self.overflow += 1
            if not q:
                del self.queues[key]
            return
        q.append(data)
        self.queued += 1
        if self.on_datagram is not None:
            self.on_datagram()

    def heard(self, link_name: str, addr: Addr, size: int, admit: bool, trusted: bool = False) -> None:
        """The daemon decoded a datagram of ``size`` bytes from ``addr`` holding a frame with a
        valid CRC (``admit``: a HEARTBEAT or a signed frame; ``trusted``: signed with our key)."""
        link = self._by_name[link_name]
        now = self._loop.time() if self._loop else 0.0
        peer = link.peers.pop(addr, None)  # re-inserted last: the dict stays in order of hearing
        if peer is None:
            if len(link.peers) >= self.max_peers:
                # least recently heard first (dict order), pending before admitted before trusted
                victim = min(link.peers, key=lambda a: (link.peers[a].trusted, link.peers[a].admitted))
                del link.peers[victim]
                self.evicted += 1
            peer = Peer(now)
        link.peers[addr] = peer
        peer.last_heard = now
        if (admit or trusted) and not peer.admitted and len(self.new_peers) < 64:
            self.new_peers.append((link.name, addr))  # logged: admitted ones only, bounded
        peer.admitted = peer.admitted or admit or trusted
        peer.trusted = peer.trusted or trusted
        if not peer.admitted:
            peer.credit = min(peer.credit + size, self.credit_cap)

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
                self.queued -= 1
                if not q:
                    del queues[key]
                if len(out) >= limit:
                    break
        return out

    # ---------------------------------------------------------------- send
    def expire_peers(self) -> list[tuple[str, Addr]]:
        """Drop silent peers; the admitted ones among them (pending ones go unremarked: a
        spoofed flood must not become a flood of log lines)."""
        now = self._loop.time() if self._loop else 0.0
        gone = []
        for link in self.links:
            for addr, peer in list(link.peers.items()):
                if now - peer.last_heard > self.peer_timeout_s:
                    del link.peers[addr]
                    if peer.admitted:
                        gone.append((link.name, addr))
        return gone

    def targets(self, link: _Link) -> list[Addr]:
        """Who gets everything on ``link``: the boot targets and the admitted peers."""
        seen = dict.fromkeys(link.boot_targets)
        for addr, peer in link.peers.items():
            if peer.admitted:
                seen.setdefault(addr)
        return list(seen)

    def send(self, frames: list[bytes]) -> None:
        """``frames`` to every boot target and admitted peer, joined into datagrams of at most
        ``MAX_SEND_DATAGRAM`` bytes (one sendto per datagram, not per frame); to a pending peer
        one frame per datagram, within its credit. A peer that does not keep up cannot make
        the loop wait or grow memory: past ``send_buffer_limit`` bytes queued in a transport,
        datagrams are dropped and counted (``send_dropped``)."""
        if not frames:
            return
        datagrams = _joined(frames) if len(frames) > 1 else frames
        limit = self.send_buffer_limit
        for link in self.links:
            tr = link.transport
            if tr is None:
                continue
            queued = tr.get_write_buffer_size  # type: ignore[attr-defined]  # asyncio's datagram transports have it
            for addr in self.targets(link):
                for d in datagrams:
                    if queued() > limit:
                        self.send_dropped += 1
                        continue
                    try:
                        tr.sendto(d, addr)
                    except OSError:
                        self.send_errors += 1
                    self.datagrams_out += 1
            for addr, peer in link.peers.items():
                if peer.admitted or addr in link.boot_targets:
                    continue
                for d in frames:
                    if len(d) > peer.credit:
                        self.withheld += 1
                        continue
                    peer.credit -= len(d)
                    try:
                        tr.sendto(d, addr)
                    except OSError:
                        self.send_errors += 1
                    self.datagrams_out += 1


def _joined(frames: list[bytes]) -> list[bytes]:
    """Consecutive frames joined into datagrams of at most MAX_SEND_DATAGRAM bytes (a frame is
    never split; MAVLink parsers read every frame of a datagram, and PX4 sends so too)."""
    out: list[bytes] = []
    batch: list[bytes] = []
    size = 0
    for f in frames:
        if batch and size + len(f) > MAX_SEND_DATAGRAM:
            out.append(b"".join(batch))
            batch, size = [], 0
        batch.append(f)
        size += len(f)
    if batch:
        out.append(b"".join(batch))
    return out
