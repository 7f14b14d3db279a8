"""The daemon's telemetry at --speed max: rates in simulated time, whatever the chunk length."""

from __future__ import annotations

import asyncio
import collections
import io
import socket

from quadsitl.link.codec import M, new_parser
from quadsitl.link.streams import DEFAULT_RATES_HZ
from quadsitl.runtime.daemon import MAX_SPEED_CHUNK_US, DaemonConfig, serve


def test_streams_keep_their_simulated_rates_in_lockstep_with_long_chunks() -> None:
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.bind(("127.0.0.1", 0))
    listener.setblocking(False)
    try:
        # lockstep for 3 simulated s, sending to the listener only (instance 56: no other test's ports)
        cfg = DaemonConfig(speed=None, instance=56, duration_s=3.0,
                           boot_targets=((listener.getsockname(),), ()))
        d = asyncio.run(serve(cfg, out=io.StringIO()))
        datagrams = []
        try:
            while True:
                datagrams.append(listener.recv(65536))
        except BlockingIOError:
            pass
    finally:
        listener.close()
    assert MAX_SPEED_CHUNK_US > 1e6 / DEFAULT_RATES_HZ[M.MAVLINK_MSG_ID_ATTITUDE]  # chunks longer than a period
    parser = new_parser(255, 190)
    stamps = collections.defaultdict(list)
    for data in datagrams:
        for m in parser.parse_buffer(data) or []:
            if hasattr(m, "time_boot_ms"):
                stamps[m.get_type()].append(m.time_boot_ms)
    sim_s = d.es.t_us * 1e-6
    assert 3.0 <= sim_s < 3.0 + MAX_SPEED_CHUNK_US * 1e-6 + 1e-9
    for name, mid in (("ATTITUDE", M.MAVLINK_MSG_ID_ATTITUDE), ("LOCAL_POSITION_NED", M.MAVLINK_MSG_ID_LOCAL_POSITION_NED)):
        ts = stamps[name]
        hz = DEFAULT_RATES_HZ[mid]
        assert abs(len(ts) - hz * sim_s) <= 1, (name, len(ts), sim_s)  # every period, none merged
        gaps = [b - a for a, b in zip(ts, ts[1:], strict=False)]
        assert ts == sorted(ts) and max(gaps) <= 1e3 / hz + 20  # at most one observer tick late
    assert len(datagrams) < sum(len(v) for v in stamps.values()) / 3  # frames joined in datagrams
