"""The daemon freezes its start-up heap out of the garbage collector while it runs.

Full collections that scan the start-up heap (modules, codec tables, the vehicle) stalled the
paced loop for 40-75 ms, each a burst of missed deadlines; bench/bench_daemon.py measures
the pacing. Here only the mechanism: frozen while the loop runs, restored after.
"""

from __future__ import annotations

import asyncio
import gc
import io

from quadsitl.runtime import daemon as daemon_mod
from quadsitl.runtime.daemon import DaemonConfig, serve


def test_start_up_heap_is_frozen_while_the_loop_runs_and_released_after(monkeypatch) -> None:
    seen: list[int] = []
    original = daemon_mod.Daemon._sim_loop

    async def spy(self) -> None:
        seen.append(gc.get_freeze_count())
        await original(self)

    monkeypatch.setattr(daemon_mod.Daemon, "_sim_loop", spy)
    before = gc.get_freeze_count()
    # lockstep, a fraction of a simulated second, on ports no other test uses (instance 57)
    cfg = DaemonConfig(speed=None, instance=57, duration_s=0.2, boot_targets=((), ()))
    d = asyncio.run(serve(cfg, out=io.StringIO()))
    assert d.es.t_us >= 200_000
    assert seen and seen[0] > before + 1000  # the start-up heap: many thousands of objects
    assert gc.get_freeze_count() == before
