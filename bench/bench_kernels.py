"""Time per call of the PID and GPI steps and of each estimator stage, replayed from real flights.

    python bench/bench_kernels.py [SCENARIO] [--gpi SCENARIO] [--tfl SCENARIO] [--seconds S] [--repeat N] [--cpu]

It flies SCENARIO (default: bench/rotorpy_circle.yaml, the PID on RotorPy's circle) once,
recording every sample the estimator gets and every (time, estimate, reference) the
controller gets; then it replays each kind of call into a fresh estimator / controller and
prints the per-call time in µs: each call timed alone (``perf_counter``, less the timer's own
cost), the median over the flight's calls, the best of N runs:

- ``pid step``: ``PidController.step`` (the wrench and its ControlOutput message), and
  ``step_wrench`` where the controller has it (what the flight stack calls per tick);
- ``gpi step``: the same replay of a GPI flight (``--gpi``, default
  ``mission/examples/gpi-helix.yaml``): ``step`` is the readable Python controller (the
  reference), ``step_wrench`` the compiled kernel (``control/gpi/kernel.py``) the stack flies;
- ``tfl step``: the same replay of a TFL path flight (``--tfl``, default
  ``mission/examples/tfl-circle.yaml``): ``step`` builds its ControlOutput every step,
  ``step_wrench`` (what the stack calls) returns the floats and builds it only when read;
- ``estimator``: ``on_imu`` split into the accumulating calls and the ones that propagate
  (every ``imu_batch_s``), ``on_position``, ``on_baro``, ``on_mag``, ``estimate``;
- ``tick``: the rest of the tick, on the flight's own inputs: the airborne physics step
  (motors, RK4 and the accelerometer's truth in one compiled call, on the flight's last
  state and command), ``Simulator.step_thrusts`` around it (wind, ground, the IMU's raw
  sample), and the trajectory sample at each control step's time (what the setpoint
  source asks; a path flight has none).

``--cpu`` times on process CPU time (``time.process_time``) instead of the wall clock: on a
loaded machine. Run it with ``QUADSITL_JIT=0`` for the Python kernels. The replayed estimator is fed the
recorded samples in their order (all of them, once per run), so its state follows the flight's.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from firmware_sim.bus import BaroSample, ImuSample, MagSample, PositionFixSample
from quadsitl.runtime.embedded import EmbeddedSim
from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
KINDS = {ImuSample: "on_imu", PositionFixSample: "on_position", BaroSample: "on_baro", MagSample: "on_mag"}


def _record(path: Path, seconds: float):
    sc = dataclasses.replace(load_scenario(path), duration_s=seconds)
    flight = build_flight(sc)
    stack = flight.es.stack
    est, ctrl = stack.estimator, stack.controllers[flight.controller]
    samples: list = []
    steps: list = []
    for kind in KINDS.values():
        fn = getattr(est, kind)
        setattr(est, kind, lambda s, fn=fn: (samples.append(s), fn(s))[1])
    # the tick's sensor tasks bind the estimator's entries when built: build them over these
    es = flight.es
    flight.es = EmbeddedSim(es.sim, stack, es.source, es.rates)
    update = stack.update_estimate
    stack.update_estimate = lambda t: (samples.append(t), update(t))[1]
    for name in ("step", "step_wrench"):
        fn = getattr(ctrl, name, None)
        if fn is not None:
            setattr(ctrl, name, lambda t, e, r, fn=fn: (steps.append((t, e, r)), fn(t, e, r))[1])
    fly(flight)
    return sc, flight, est, ctrl, samples, steps


def _timer_cost(clock) -> float:
    ts = []
    for _ in range(20000):
        t0 = clock()
        ts.append(clock() - t0)
    return sorted(ts)[len(ts) // 2]


def _replay_estimator(sc, flight, samples, clock) -> dict[str, list[float]]:
    """Each call's CPU time, by kind (on_imu split by whether it propagated)."""
    fresh = build_flight(sc).es.stack.estimator
    times: dict[str, list[float]] = {}
    for s in samples:
        if isinstance(s, int):
            t0 = clock()
            fresh.estimate(s)
            times.setdefault("estimate", []).append(clock() - t0)
            continue
        kind = KINDS[type(s)]
        fn = getattr(fresh, kind)
        if kind == "on_imu":
            before = fresh._t_imu
            t0 = clock()
            fn(s)
            dt = clock() - t0
            kind = "on_imu (propagates)" if fresh._t_imu != before else "on_imu (accumulates)"
        else:
            t0 = clock()
            fn(s)
            dt = clock() - t0
        times.setdefault(kind, []).append(dt)
    return times


def _replay_controller(sc, steps, name: str, clock) -> float:
    flight = build_flight(sc)
    ctrl = flight.es.stack.controllers[flight.controller]
    fn = getattr(ctrl, name)
    ts = []
    for t, e, r in steps:
        t0 = clock()
        fn(t, e, r)
        ts.append(clock() - t0)
    return sorted(ts)[len(ts) // 2]


def _tick_rows(flight, steps, clock) -> dict[str, float]:
    """Median seconds per call of the tick's plant and reference pieces (module docstring)."""
    sim = flight.es.sim
    bank, thrusts = sim._rotors, flight.es.stack.thrusts
    rows: dict[str, float] = {}
    ts = []
    for _ in range(2000):
        s = sim.state
        t0 = clock()
        sim._physics(s, bank.state, bank.loss, thrusts, 0.0, 0.0, 0.0, 0.001, sim._k, sim._kr)
        ts.append(clock() - t0)
    rows["physics_step (one compiled call)"] = sorted(ts)[len(ts) // 2]
    ts = []
    for _ in range(2000):
        t = sim.t_us
        t0 = clock()
        sim.step_thrusts(t, thrusts)
        ts.append(clock() - t0)
    rows["step_thrusts (the physics tick)"] = sorted(ts)[len(ts) // 2]
    if flight.trajectory is not None:
        sample, ts = flight.trajectory.sample, []
        for t_us, _e, _r in steps:
            t0 = clock()
            sample(t_us * 1e-6)
            ts.append(clock() - t0)
        rows[f"{type(flight.trajectory).__name__}.sample"] = sorted(ts)[len(ts) // 2]
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default=str(ROOT / "bench/rotorpy_circle.yaml"))
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--gpi", default=str(ROOT / "mission/examples/gpi-helix.yaml"),
                    help="the GPI flight whose steps are replayed")
    ap.add_argument("--tfl", default=str(ROOT / "mission/examples/tfl-circle.yaml"),
                    help="the TFL path flight whose steps are replayed")
    ap.add_argument("--cpu", action="store_true", help="process CPU time instead of the wall clock")
    args = ap.parse_args()
    clock = time.process_time if args.cpu else time.perf_counter
    overhead = _timer_cost(clock)
    sc, flight, _est, ctrl, samples, steps = _record(Path(args.scenario), args.seconds)
    print(f"{Path(args.scenario).name} [{flight.controller}], {args.seconds:.0f} s: "
          f"{len(steps)} controller steps, {len(samples)} estimator calls; median µs per call, best of {args.repeat}"
          f"{' (process CPU time)' if args.cpu else ''}")
    _controller_rows(sc, flight, ctrl, steps, args.repeat, clock, overhead)
    per_kind: dict[str, float] = {}
    counts: dict[str, int] = {}
    for _ in range(args.repeat):
        for kind, ts in _replay_estimator(sc, flight, samples, clock).items():
            med = sorted(ts)[len(ts) // 2] - overhead
            per_kind[kind] = min(per_kind.get(kind, med), med)
            counts[kind] = len(ts)
    for kind in sorted(per_kind):
        print(f"  estimator {kind:24s} {1e6 * per_kind[kind]:7.2f}   ({counts[kind]} calls)")
    tick: dict[str, float] = {}
    for _ in range(args.repeat):
        for name, med in _tick_rows(flight, steps, clock).items():
            tick[name] = min(tick.get(name, med), med - overhead)
    for name, best in tick.items():
        print(f"  tick {name:34s} {1e6 * best:7.2f}")
    for other in (args.gpi, args.tfl):
        sc, flight, _est, ctrl, _samples, steps = _record(Path(other), args.seconds)
        print(f"{Path(other).name} [{flight.controller}], {args.seconds:.0f} s: {len(steps)} controller steps")
        _controller_rows(sc, flight, ctrl, steps, args.repeat, clock, overhead)


def _controller_rows(sc, flight, ctrl, steps, repeat: int, clock, overhead: float) -> None:
    names = ["step"] + (["step_wrench"] if hasattr(ctrl, "step_wrench") else [])
    for name in names:
        best = min(_replay_controller(sc, steps, name, clock) for _ in range(repeat))
        print(f"  {flight.controller} {name:28s} {1e6 * (best - overhead):7.2f}")


if __name__ == "__main__":
    main()
