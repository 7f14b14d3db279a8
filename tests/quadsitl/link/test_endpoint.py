"""The UDP endpoint over loopback: boot targets, peer admission and credit, expiry, bounds."""

from __future__ import annotations

import asyncio
import socket

from quadsitl.link.endpoint import UdpEndpoint, px4_boot_targets, px4_ports


def test_px4_port_layout():
    assert px4_ports(3) == (18573, 14583)
    assert px4_boot_targets(3) == ((("127.0.0.1", 14550),), (("127.0.0.1", 14543),))


def _sock() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.setblocking(False)
    return s


async def _recv(s: socket.socket, timeout_s: float = 1.0) -> bytes | None:
    loop = asyncio.get_running_loop()
    try:
        return await asyncio.wait_for(loop.sock_recv(s, 2048), timeout_s)
    except TimeoutError:
        return None


def test_boot_target_peers_and_expiry():
    async def main():
        listener, peer = _sock(), _sock()
        gcs_port, api_port = px4_ports(25)
        ep = UdpEndpoint("127.0.0.1", [("gcs", gcs_port, (listener.getsockname(),)), ("api", api_port, ())],
                         peer_timeout_s=0.3, queue_limit=5)
        await ep.start()
        try:
            ep.send([b"boot"])
            assert await _recv(listener) == b"boot"  # sent from boot, before anyone talked
            assert await _recv(peer, 0.2) is None
            peer.sendto(b"hello", ("127.0.0.1", api_port))
            await asyncio.sleep(0.05)
            assert ep.drain(10) == [(b"hello", peer.getsockname(), "api")]
            ep.send([b"not yet"])
            assert await _recv(peer, 0.2) is None  # a datagram alone makes no peer
            assert await _recv(listener) == b"not yet"
            ep.heard("api", peer.getsockname(), 5, admit=True)
            ep.send([b"reply"])
            assert await _recv(peer) == b"reply" and await _recv(listener) == b"reply"
            for i in range(10):  # the queue is bounded: the excess is counted, not kept
                peer.sendto(b"x%d" % i, ("127.0.0.1", api_port))
            await asyncio.sleep(0.1)
            assert len(ep.drain(100)) == 5 and ep.overflow == 5
            # a flooding peer does not delay another one: draining takes one per peer in turn
            flood = _sock()
            for _ in range(5):
                flood.sendto(b"junk", ("127.0.0.1", gcs_port))
            peer.sendto(b"legit", ("127.0.0.1", api_port))
            await asyncio.sleep(0.1)
            first_two = [d for d, _a, _l in ep.drain(2)]
            assert sorted(first_two) == [b"junk", b"legit"]
            assert len(ep.drain(100)) == 4 and not ep.pending()
            flood.close()
            ep.heard("api", peer.getsockname(), 5, admit=True)
            await asyncio.sleep(0.4)
            assert ("api", peer.getsockname()) in ep.expire_peers()
            ep.send([b"after"])
            assert await _recv(listener) == b"after"
            assert await _recv(peer, 0.2) is None  # a silent peer is no longer sent to
        finally:
            ep.close()
            listener.close()
            peer.close()

    asyncio.run(main())


def test_pending_peer_gets_no_more_than_it_sent_and_table_is_bounded():
    async def main():
        gcs_port, api_port = px4_ports(26)
        ep = UdpEndpoint("127.0.0.1", [("gcs", gcs_port, ()), ("api", api_port, ())], max_peers=3, max_datagram=64)
        await ep.start()
        socks = [_sock() for _ in range(5)]
        try:
            a = socks[0]
            ep.heard("gcs", a.getsockname(), 10, admit=False)  # a valid 10-byte frame, no HEARTBEAT
            ep.send([b"x" * 6, b"y" * 6, b"z" * 3])
            got = [await _recv(a, 0.2) for _ in range(3)]
            assert got == [b"x" * 6, b"z" * 3, None]  # 9 of its 10 bytes of credit; y did not fit
            assert ep.withheld == 1
            a.sendto(b"q" * 65, ("127.0.0.1", gcs_port))  # oversized: dropped before anything else
            await asyncio.sleep(0.05)
            assert ep.oversized == 1 and not ep.pending()
            for s in socks[1:]:
                ep.heard("gcs", s.getsockname(), 10, admit=True)
            peers = ep.links[0].peers
            assert len(peers) == 3 and a.getsockname() not in peers and ep.evicted == 2
            assert list(peers) == [s.getsockname() for s in socks[2:]]  # the oldest went first
            # a signed ground station stays however many new sources come and go
            ep.heard("gcs", socks[2].getsockname(), 10, admit=True, trusted=True)
            ep.heard("gcs", socks[3].getsockname(), 10, admit=False)
            for port in range(5):
                ep.heard("gcs", ("127.0.0.1", 1000 + port), 10, admit=True)
            assert socks[2].getsockname() in peers and ep.links[0].peers[socks[2].getsockname()].trusted
        finally:
            ep.close()
            for s in socks:
                s.close()

    asyncio.run(main())
