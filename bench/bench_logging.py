"""Real-time factor of a lockstep ``quadsitl fly`` run with and without recording.

Usage: ``python bench/bench_logging.py [SCENARIO.yaml] [--duration S] [--log-hz HZ] [--repeats N]``

Variants: no recording; rerun to an ``.rrd`` file (``--rrd``); the ``.npz`` series
(``--series``); both. The variants are flown round-robin ``--repeats`` times and the best
run of each is kept (the machine is shared and noisy); times include the recorder's final
flush and close. Two real-time factors per variant: simulated seconds per wall second, and
per CPU second of this process (all its threads, so rerun's background encoder counts too —
the steadier figure on a loaded machine). Also the time spent inside the observers
themselves (capture and batched sends, on the control loop's thread). Prints the ratio
RTF(with)/RTF(without); the target is a drop below 20 %.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

from quadsitl.log.rerun_log import RerunLogger, airframe_from, open_recording
from quadsitl.log.series import SeriesRecorder
from quadsitl.runtime.flight import build_flight, fly
from quadsitl.runtime.scheduler import period_us_from_hz
from quadsitl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


class Timed:
    """Wraps an observer and adds up the wall time spent inside it."""

    def __init__(self, fn) -> None:
        self.fn, self.spent_s = fn, 0.0

    def __call__(self, es) -> None:
        t0 = time.perf_counter()
        self.fn(es)
        self.spent_s += time.perf_counter() - t0


def one_run(scenario, variant: str, log_period_us: int, tmp: Path) -> tuple[float, float, float]:
    """(wall s, CPU s, s inside observers) for one flight."""
    flight = build_flight(scenario)
    closers, timed = [], []
    if variant in ("rrd", "rrd+series"):
        logger = RerunLogger(open_recording(rrd_path=tmp / "bench.rrd"), airframe=airframe_from(scenario.vehicle))
        timed.append(Timed(logger))
        flight.es.add_observer(log_period_us, timed[-1])
        closers.append(logger.close)
    if variant in ("series", "rrd+series"):
        rec = SeriesRecorder()
        timed.append(Timed(rec))
        flight.es.add_observer(log_period_us, timed[-1])
        closers.append(lambda: rec.save(tmp / "bench.npz"))
    t0, c0 = time.perf_counter(), time.process_time()
    fly(flight)
    t1 = time.perf_counter()
    for close in closers:
        close()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    # closing counts only when there is something to close: with no recorder the interval
    # would be a preemption of this process on a loaded machine (2 ms seen), not the loggers'
    closing_s = time.perf_counter() - t1 if closers else 0.0
    return wall, cpu, sum(t.spent_s for t in timed) + closing_s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario", nargs="?", default=str(ROOT / "mission/examples/tfl-paper.yaml"))
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--log-hz", type=float, default=50.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    scenario = dataclasses.replace(load_scenario(args.scenario), duration_s=args.duration)
    period = period_us_from_hz(args.log_hz)
    variants = ("none", "rrd", "series", "rrd+series")
    runs: dict[str, list[tuple[float, float, float]]] = {v: [] for v in variants}
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for _ in range(args.repeats):
            for variant in variants:
                runs[variant].append(one_run(scenario, variant, period, tmp))
        rrd_mb = (tmp / "bench.rrd").stat().st_size / 1e6
    sim = args.duration
    print(f"scenario {scenario.name}, {sim:g} s simulated, logging at {args.log_hz:g} Hz, "
          f"best of {args.repeats} (round-robin); .rrd {rrd_mb:.1f} MB")
    best = {v: (min(r[0] for r in runs[v]), min(r[1] for r in runs[v]), min(r[2] for r in runs[v])) for v in variants}
    for v in variants:
        wall, cpu, inside = best[v]
        print(f"{v:11s} RTF wall {sim / wall:7.2f}×   RTF cpu {sim / cpu:7.2f}×   "
              f"inside observers+close {1e3 * inside:7.1f} ms ({100 * inside / wall:4.1f} % of wall)")
    for v in variants[1:]:
        rw = best["none"][0] / best[v][0]
        rc = best["none"][1] / best[v][1]
        print(f"ratio RTF({v})/RTF(none): wall {rw:.3f} (drop {100 * (1 - rw):5.1f} %), "
              f"cpu {rc:.3f} (drop {100 * (1 - rc):5.1f} %)")


if __name__ == "__main__":
    main()
