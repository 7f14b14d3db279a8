"""Campaign throughput: simulated vehicle-seconds per wall second, by backend and worker count.

    python bench/bench_campaign.py [CAMPAIGN] [--n-samples N] [--workers N] [--no-ray]

(The test runs it on 1 sample per part of small.yaml with its flights cut to 4 s.)

Flies the same campaign (default: mission/examples/campaigns/small.yaml, ``--n-samples``
per part) on one worker in process, on a local process pool of all cores, and on a local
Ray with one and with all cores, and prints for each the throughput (the simulated seconds
of every flight, summed, over the wall time from the first submission to the last row,
pool start-up included; Ray's own start-up is timed apart) and the scaling efficiency
(throughput on N workers over N times that on one). It also checks that every backend gave
the same rows. On a machine shared with other work the efficiency reads low: the load
average is printed first, and for the serial and pool rows the simulated seconds per CPU
second (this process and its workers), which the load does not change: equal figures mean
the pool adds no work of its own, so its efficiency on idle cores is the parallel share.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import tempfile
import time
from pathlib import Path

from quadsitl.campaign.results import UNREPEATABLE, ResultsWriter, columns_for
from quadsitl.campaign.runner import Backend, default_workers, run_flights
from quadsitl.campaign.sampler import flights
from quadsitl.campaign.spec import load_campaign

ROOT = Path(__file__).resolve().parents[1]


def _cpu_s() -> float:
    """CPU seconds of this process and of its reaped children (the pool's workers)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def run(tasks: list, backend: Backend) -> tuple[float, float, list[dict]]:
    cols = columns_for(dict.fromkeys(k for t in tasks for k in t.values))
    with tempfile.TemporaryDirectory() as tmp:
        writer = ResultsWriter(Path(tmp), cols, {"campaign_sha256": "bench", "n_rows": len(tasks)}, resume=False)
        report = run_flights(tasks, writer, backend, progress=False)
        writer.close()
        rows = sorted(writer.rows, key=lambda r: r["row"])
    return report.sim_s, report.wall_s, [{k: v for k, v in r.items() if k not in UNREPEATABLE} for r in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign", nargs="?", default=str(ROOT / "mission/examples/campaigns/small.yaml"))
    ap.add_argument("--n-samples", type=int, default=4, help="samples per part (default 4)")
    ap.add_argument("--workers", type=int, default=default_workers(), help="'all cores' (default: this machine's)")
    ap.add_argument("--no-ray", action="store_true", help="skip the Ray rows")
    a = ap.parse_args()
    tasks = flights(load_campaign(a.campaign, n_samples=a.n_samples))
    n = a.workers
    print(f"{a.campaign}: {len(tasks)} flights, {n} cores; load average {os.getloadavg()[0]:.2f} "
          f"(1 min) before the runs")
    results: dict[str, tuple[float, float]] = {}
    reference = None

    def row(name: str, backend: Backend) -> None:
        nonlocal reference
        cpu0 = _cpu_s()
        sim_s, wall_s, rows = run(tasks, backend)
        cpu_s = _cpu_s() - cpu0
        results[name] = (sim_s, wall_s)
        # compared as JSON text: a metric with no samples in its window is NaN, and NaN != NaN
        same = "" if reference is None else ("  rows identical" if json.dumps(rows) == json.dumps(reference)
                                             else "  ROWS DIFFER")
        reference = reference or rows
        # Ray's workers are not our children: their CPU time is not visible here
        cpu = "" if backend.kind == "ray" else f", {sim_s / cpu_s:5.1f} vehicle-s per CPU-s"
        print(f"  {name:14s} {sim_s:8.1f} vehicle-s in {wall_s:6.1f} s wall: "
              f"{sim_s / wall_s:7.1f} vehicle-s/s{cpu}{same}")

    row("serial ×1", Backend("serial"))
    row(f"pool ×{n}", Backend("pool", workers=n))
    if not a.no_ray:
        import ray

        t0 = time.perf_counter()
        ray.init(num_cpus=n, include_dashboard=False, log_to_driver=False)
        print(f"  (ray.init: {time.perf_counter() - t0:.1f} s, not counted)")
        try:
            row("ray ×1", Backend("ray", workers=1))
            row(f"ray ×{n}", Backend("ray", workers=n))
        finally:
            ray.shutdown()

    def rate(name: str) -> float:
        sim_s, wall_s = results[name]
        return sim_s / wall_s

    print(f"scaling efficiency, pool ×{n} vs serial ×1: {rate(f'pool ×{n}') / (n * rate('serial ×1')):.0%}")
    if not a.no_ray:
        print(f"scaling efficiency, ray ×{n} vs ray ×1:    {rate(f'ray ×{n}') / (n * rate('ray ×1')):.0%}")
        print(f"ray ×{n} against pool ×{n}:                 {rate(f'ray ×{n}') / rate(f'pool ×{n}'):.0%}")


if __name__ == "__main__":
    main()
