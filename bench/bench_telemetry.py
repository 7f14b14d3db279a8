"""What telemetry costs per simulated second, piece by piece, in one process (CPU time).

A daemon (not served: its pieces are called directly) hovers; then, over the same simulated
seconds, the telemetry streams at their default rates are built and encoded

- through ``link/fastpack.py`` (what the daemon does), and
- through pymavlink's encoder (the same values as pymavlink message objects: the old path),

and the frames one chunk of ``--speed max`` produces are sent to two UDP listeners, joined into
datagrams (``UdpEndpoint.send``) and one sendto per frame (the old path). Printed: ms of CPU per
simulated second for each, and µs per message. At 150x real time a simulated second has 6.7 ms.

    python bench/bench_telemetry.py [--seconds 60]
"""

from __future__ import annotations

import argparse
import asyncio
import socket
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the checkout this script is in

from quadsitl.link.fastpack import Packed
from quadsitl.runtime.daemon import MAX_SPEED_CHUNK_US, Daemon, DaemonConfig
from quadsitl.runtime.observer import OBSERVER_PERIOD_US


def _as_pymavlink(msgs: list) -> list:
    return [m.message() if isinstance(m, Packed) else m for m in msgs]


async def main(seconds: float, instance: int) -> None:
    sinks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2)]
    for s in sinks:
        s.bind(("127.0.0.1", 0))
        s.setblocking(False)
    targets = tuple((s.getsockname(),) for s in sinks)
    cfg = DaemonConfig(speed=None, instance=instance, boot_targets=targets)  # type: ignore[arg-type]
    d = Daemon(cfg)
    await d.endpoint.start()
    try:
        es = d.es
        es.run_until(5_000_000)
        assert d.commander.arm(es.t_us).ok and d.commander.takeoff(es.t_us).ok
        es.run_until(15_000_000)
        link, streams = d.link, d.link.streams
        ticks = int(seconds * 1e6 / OBSERVER_PERIOD_US)
        t_start = es.t_us

        def build(t0: int, pymavlink: bool) -> tuple[float, int, list[bytes]]:
            """CPU s to build and encode every stream due over the window, messages, frames."""
            streams._next_us = {mid: t0 for mid in streams._next_us}
            streams._earliest_us = 0
            link.codec.tx.seq = 0
            frames: list[bytes] = []
            n = 0
            c0 = time.process_time()
            for k in range(ticks):
                msgs = streams.on_tick(t0 + k * OBSERVER_PERIOD_US)
                if pymavlink:
                    msgs = _as_pymavlink(msgs)
                n += len(msgs)
                frames += link.encode(msgs)
            return time.process_time() - c0, n, frames

        # the same view (the hovering estimate) for both: only the encoding differs
        build(t_start, False)  # warm
        old_s, n_old, old_frames = build(t_start, True)
        new_s, n_new, new_frames = build(t_start, False)
        same = old_frames == new_frames
        per_chunk = MAX_SPEED_CHUNK_US // OBSERVER_PERIOD_US
        chunks = [new_frames[i : i + 7 * per_chunk // 5] for i in range(0, len(new_frames), 7 * per_chunk // 5)]
        ep = d.endpoint

        def send(joined: bool) -> float:
            c0 = time.process_time()
            for c in chunks:
                if joined:
                    ep.send(c)
                else:
                    for f in c:
                        ep.send([f])
            await_s = time.process_time() - c0
            for s in sinks:  # empty the listeners' buffers between the two runs
                try:
                    while s.recv(65536):
                        pass
                except BlockingIOError:
                    pass
            return await_s

        one_s = send(False)
        joined_s = send(True)
        print(f"{seconds:g} simulated s hovering, {n_new} messages ({n_new / seconds:.1f} per simulated s), "
              f"frames of both paths identical: {same}")
        print(f"  build + encode, pymavlink objects and encoder: {old_s / seconds * 1e3:.3f} ms CPU per simulated s "
              f"({old_s / n_old * 1e6:.1f} µs per message)")
        print(f"  build + encode, fastpack layouts:              {new_s / seconds * 1e3:.3f} ms CPU per simulated s "
              f"({new_s / n_new * 1e6:.1f} µs per message)")
        print(f"  send to 2 targets, one sendto per frame:       {one_s / seconds * 1e3:.3f} ms CPU per simulated s")
        print(f"  send to 2 targets, frames joined per chunk:    {joined_s / seconds * 1e3:.3f} ms CPU per simulated s "
              f"({len(chunks)} chunks of {MAX_SPEED_CHUNK_US / 1e3:g} ms)")
    finally:
        d.endpoint.close()
        if d.planning is not None:
            d.planning.worker.close()
        for s in sinks:
            s.close()


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--instance", type=int, default=47)
    a = ap.parse_args()
    asyncio.run(main(a.seconds, a.instance))
