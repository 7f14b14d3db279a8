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


def test_frames_are_joined_into_datagrams_under_the_size_limit_and_parse_whole():
    from quadsitl.link.codec import Codec, M, new_parser
    from quadsitl.link.endpoint import MAX_SEND_DATAGRAM
    from quadsitl.link.fastpack import packed

    codec = Codec(3)
    frames = [codec.encode(packed(M.MAVLINK_MSG_ID_ATTITUDE, (k, 0.1 * k, 0.2, 0.3, 0.01, 0.02, 0.03)))
              for k in range(60)]  # 60 frames of 39 bytes: more than one datagram's worth

    async def main():
        listener = _sock()
        # ports the system picks: no other test's (or a parallel run's) vehicle can hold them
        ep = UdpEndpoint("127.0.0.1", [("gcs", 0, (listener.getsockname(),)), ("api", 0, ())])
        await ep.start()
        try:
            ep.send(frames)
            got = []
            while (d := await _recv(listener, 0.3)) is not None:
                got.append(d)
            return got, ep.datagrams_out
        finally:
            ep.close()
            listener.close()

    got, out = asyncio.run(main())
    assert len(frames[1]) == 40 and len(got) == out == 2  # 35 frames of 40 bytes fill the first
    assert all(len(d) <= MAX_SEND_DATAGRAM for d in got)
    assert b"".join(got) == b"".join(frames)  # in order, no frame split across datagrams
    parser = new_parser(255, 190)
    msgs = [m for d in got for m in parser.parse_buffer(d)]
    assert [m.time_boot_ms for m in msgs] == list(range(60))


class _StuckTransport:
    """A transport whose peer does not keep up: everything sent stays queued in it."""

    def __init__(self) -> None:
        self.queued = 0
        self.sent = 0

    def get_write_buffer_size(self) -> int:
        return self.queued

    def sendto(self, data: bytes, addr) -> None:
        self.queued += len(data)
        self.sent += 1


def test_a_peer_that_does_not_keep_up_has_datagrams_dropped_never_queued_without_bound():
    ep = UdpEndpoint("127.0.0.1", [("gcs", 1, (("127.0.0.1", 9),))], send_buffer_limit=10_000)
    tr = _StuckTransport()
    ep.links[0].transport = tr  # type: ignore[assignment]
    for _ in range(1000):
        ep.send([b"f" * 100])
    assert tr.queued <= 10_000 + 100  # bounded: the limit plus the last datagram let through
    assert tr.sent == 101 and ep.send_dropped == 1000 - 101
