"""What building a flight costs for vehicles never flown before: the set-up a campaign pays per flight.

    python bench/bench_build.py [CAMPAIGN] [--part NAME] [--n-samples N]

Builds (``build_flight``, no flying) the PID flight of each of the first N samples of a
campaign part (default: mission/examples/campaigns/envelope.yaml, trajectories-mocap, 5),
every sample its own sampled airframe (mass, inertia, arm length, rotor lags), in a fresh
plant-kernel cache (``QUADSITL_KERNEL_CACHE`` set to a new temporary directory), after one
warm-up build of mission/examples/hover.yaml that compiles what does not depend on the
airframe. Prints the process CPU time of each build and how many plant-kernel sources the
cache holds at the end: one per airframe structure, not one per airframe.
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("campaign", nargs="?", default=str(ROOT / "mission/examples/campaigns/envelope.yaml"))
    ap.add_argument("--part", default="trajectories-mocap")
    ap.add_argument("--n-samples", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        os.environ["QUADSITL_KERNEL_CACHE"] = cache  # read by the plant at each build
        from quadsitl.campaign.sampler import flights
        from quadsitl.campaign.spec import load_campaign
        from quadsitl.runtime.flight import build_flight
        from quadsitl.scenario import load_scenario, scenario_from_mapping

        tasks = [t for t in flights(load_campaign(args.campaign, n_samples=args.n_samples, parts=[args.part]))
                 if t.controller == "pid"]
        t0 = time.process_time()
        build_flight(load_scenario(ROOT / "mission/examples/hover.yaml"))
        print(f"warm-up build (hover.yaml, the airframe-independent kernels too): {time.process_time() - t0:.2f} s CPU")
        costs = []
        for t in tasks:
            scenario = scenario_from_mapping(copy.deepcopy(dict(t.scenario)), t.source)
            c0 = time.process_time()
            build_flight(scenario)
            costs.append(time.process_time() - c0)
            print(f"  {args.part} sample {t.sample}: build {costs[-1]:.2f} s CPU")
        n_sources = len(list(Path(cache).glob("rk4_*.py")))
    print(f"{len(costs)} never-flown vehicles: build median {statistics.median(costs):.2f} s CPU, "
          f"max {max(costs):.2f} s; plant-kernel sources in the cache: {n_sources}")


if __name__ == "__main__":
    main()
