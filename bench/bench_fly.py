"""Real-time factor of the whole `quadsitl fly` loop, and what one simulated second costs.

    python bench/bench_fly.py [SCENARIO ...] [--seconds S] [--controller NAME] [--cpu]

For each scenario (default: mission/examples/hover.yaml) it flies S simulated seconds in
lockstep (physics 1 kHz, IMU sampled at 1 kHz and delivered at 250 Hz, controller 500 Hz,
estimator 250 Hz, the profile's position/baro/mag rates) and prints the real-time factor;
then it flies again with a timer around each stage and prints the wall time per simulated second spent in each (the timers
add a little overhead of their own, shown as "other").

With ``--cpu`` every figure is on process CPU time (``time.process_time``) instead of wall
time: on a shared machine, other processes' load then does not count against the loop (the
per-stage timers cost a little more, a system call each).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from quadsitl.runtime.embedded import EmbeddedSim
from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def _timed(fn, acc: dict, key: str, perf):

    def wrapper(*args):
        t0 = perf()
        out = fn(*args)
        acc[key] = acc.get(key, 0.0) + perf() - t0
        return out

    return wrapper


class _TimedAllocator:
    # Allocator is slotted, so its method cannot be wrapped in place.
    def __init__(self, inner, acc: dict, clock) -> None:
        self.allocate = _timed(inner.allocate, acc, "allocation", clock)
        self.allocate_floats = _timed(inner.allocate_floats, acc, "allocation", clock)


def breakdown(path: Path, seconds: float, controller: str | None, clock=time.perf_counter) -> None:
    """``clock``: time.perf_counter (wall) or time.process_time (``--cpu``)."""
    sc = dataclasses.replace(load_scenario(path), duration_s=seconds)
    flight = build_flight(sc, controller=controller)
    es = flight.es
    acc: dict[str, float] = {}
    sim, stack = es.sim, es.stack
    sim.step_thrusts = _timed(sim.step_thrusts, acc, "physics (RK4 + rotors + ground + wind)", clock)
    sim.sensors.poll = _timed(sim.sensors.poll, acc, "sensor sampling (all sensors)", clock)
    stack.estimator.on_imu = _timed(stack.estimator.on_imu, acc, "estimator: IMU propagation", clock)
    stack.estimator.on_position = _timed(stack.estimator.on_position, acc, "estimator: position fix", clock)
    stack.estimator.on_baro = _timed(stack.estimator.on_baro, acc, "estimator: baro", clock)
    stack.estimator.on_mag = _timed(stack.estimator.on_mag, acc, "estimator: mag", clock)
    stack.estimator.estimate = _timed(stack.estimator.estimate, acc, "estimator: publish", clock)
    es.source.setpoint = _timed(es.source.setpoint, acc, "setpoint source (reference sample)", clock)
    ctrl = stack.controllers[flight.controller]
    name = "step_wrench" if hasattr(ctrl, "step_wrench") else "step"  # what the stack calls per tick
    setattr(ctrl, name, _timed(getattr(ctrl, name), acc, f"controller step ({flight.controller})", clock))
    stack.allocator = _TimedAllocator(stack.allocator, acc, clock)
    # the tick's tasks bind their callees once, when built: build them again over the timed ones
    flight.es = EmbeddedSim(sim, stack, es.source, es.rates)
    t0 = clock()
    m = fly(flight)
    wall = clock() - t0
    kind = "CPU" if clock is time.process_time else "wall"
    print(f"  breakdown (ms of {kind} time per simulated second, timers on: {m['sim_s'] / wall:.0f}×)")
    for key, v in sorted(acc.items(), key=lambda kv: -kv[1]):
        print(f"    {key:42s} {1e3 * v / m['sim_s']:7.2f}")
    print(f"    {'other (tick loop, stack, observers, timers)':42s} {1e3 * (wall - sum(acc.values())) / m['sim_s']:7.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=[str(ROOT / "mission/examples/hover.yaml")])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--controller")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cpu", action="store_true", help="measure process CPU time, not wall time")
    args = ap.parse_args()
    clock = time.process_time if args.cpu else time.perf_counter
    for s in args.scenarios:
        path = Path(s)
        sc = dataclasses.replace(load_scenario(path), duration_s=args.seconds)
        rtfs, cpu_rtfs = [], []
        for _ in range(args.repeat):
            flight = build_flight(sc, controller=args.controller)
            c0 = time.process_time()
            m = fly(flight)
            cpu = time.process_time() - c0
            rtfs.append(m["real_time_factor"])
            cpu_rtfs.append(m["sim_s"] / cpu if cpu > 0 else float("inf"))
        ctrl = args.controller or sc.controller
        for label, xs in (("wall", rtfs), ("CPU", cpu_rtfs)):
            print(f"{path.name} [{ctrl}]: fly loop real-time factor ({label}) best {max(xs):.1f}×, "
                  f"median {sorted(xs)[len(xs) // 2]:.1f}× over {args.repeat} runs of {args.seconds:.0f} s")
        breakdown(path, args.seconds, args.controller, clock)


if __name__ == "__main__":
    main()
