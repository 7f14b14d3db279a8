"""Fly a campaign's flights on a backend and stream the rows to the results as they finish.

One flight is ``fly_task``: the scenario loader, ``build_flight`` and ``fly`` of
``quadsitl fly``, nothing else, so a row is what ``quadsitl fly`` reports for its scenario.
Backends are interchangeable iterators of finished rows (in completion order):

- ``serial``: in this process (one worker);
- ``pool``: a local process pool, one process per core by default;
- ``ray``: Ray tasks on a local Ray (``address=None``) or an existing cluster, streamed
  back with ``ray.wait``; a task whose worker dies is retried (``max_retries``).

Ctrl-C stops a campaign cleanly: pending flights are cancelled, the flights in progress are
dropped (a ``--resume`` flies them again), every finished row stays on disk.
"""

from __future__ import annotations

import copy
import json
import math
import os
import signal
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import yaml

from quadsitl.campaign.results import METRIC_COLUMNS
from quadsitl.campaign.sampler import FlightTask

RAY_MAX_RETRIES = 3
CHECKPOINT_S = 5.0


def scenario_yaml(scenario: dict) -> str:
    """One line of YAML (flow style): the scenario, exactly (floats round-trip)."""
    return yaml.safe_dump(scenario, default_flow_style=True, width=math.inf, sort_keys=False).strip()


def fly_scenario(scenario: dict, source: str, *, attach: Callable[[Any], None] | None = None) -> dict:
    """Fly one scenario mapping as ``quadsitl fly`` does; metrics keyed by result column.

    ``attach(flight)`` may add recorders before the flight (``replay --rrd``). A controller
    or stack exception is a row with status ``error``, not a lost campaign.
    """
    from quadsitl.runtime.flight import build_flight, fly
    from quadsitl.scenario import scenario_from_mapping

    flight = None
    try:
        flight = build_flight(scenario_from_mapping(copy.deepcopy(scenario), source))
        if attach is not None:
            attach(flight)
        m = dict(fly(flight))
    except Exception as exc:  # noqa: BLE001 - a failing controller is a result, not a crash of ours
        return {"status": "error", "crash_reason": f"{type(exc).__name__}: {exc}", "crashed": False,
                "sim_s": flight.es.t_us * 1e-6 if flight is not None else 0.0}
    m["stack_status"] = m.pop("status", None)
    m["status"] = "crashed" if m["crashed"] else "ok"
    known = set(METRIC_COLUMNS)
    extra = {k: v for k, v in m.items() if k not in known and k not in ("scenario", "controller", "seed")}
    out = {k: m.get(k) for k in METRIC_COLUMNS if k != "extra_metrics"}
    out["final_pos_ned_m"] = json.dumps(m.get("final_pos_ned_m"))
    out["extra_metrics"] = json.dumps(extra, sort_keys=True) if extra else None
    return out


def fly_task(task: dict) -> dict:
    """A row from a task (a plain dict, so that any backend can ship it)."""
    row = {"row": task["row"], "part": task["part"], "sample": task["sample"],
           "controller": task["controller"], "seed": task["seed"], **task["values"]}
    row.update(fly_scenario(task["scenario"], task["source"]))
    row["scenario_yaml"] = scenario_yaml(task["scenario"])
    return row


def task_payload(t: FlightTask) -> dict:
    return asdict(t)


# --------------------------------------------------------------------------- backends


@dataclass(frozen=True, slots=True)
class Backend:
    kind: str  # serial | pool | ray
    workers: int | None = 1  # ray: None takes every CPU of the cluster
    address: str | None = None  # ray: None starts a local Ray


def serial_rows(tasks: Sequence[dict], backend: Backend) -> Iterator[dict]:
    for t in tasks:
        yield fly_task(t)


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C for the pool


def pool_rows(tasks: Sequence[dict], backend: Backend) -> Iterator[dict]:
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    import quadsitl.runtime.flight  # noqa: F401 - imported once here, inherited by forked workers

    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    pool = ProcessPoolExecutor(max_workers=backend.workers, mp_context=ctx, initializer=_ignore_sigint)
    pending = set()
    try:
        queue = list(tasks)
        queue.reverse()
        # a bounded window of submitted flights: cancelling on Ctrl-C is then immediate
        while queue or pending:
            while queue and len(pending) < 2 * backend.workers:
                pending.add(pool.submit(fly_task, queue.pop()))
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                yield fut.result()
    finally:
        for fut in pending:
            fut.cancel()
        procs = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        if pending:  # interrupted: do not wait for the flights in progress
            for p in procs:
                p.terminate()
        for p in procs:
            p.join(timeout=5)


def ray_rows(tasks: Sequence[dict], backend: Backend, *, fn: Callable[[dict], dict] = fly_task) -> Iterator[dict]:
    """Flights as Ray tasks, at most ``backend.workers`` at a time (``None``: as many as the
    cluster has CPUs), each result taken as it finishes."""
    import ray

    started = False
    if not ray.is_initialized():
        if backend.address is None:
            ray.init(num_cpus=backend.workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=backend.address, log_to_driver=False)
        started = True
    window = backend.workers or max(int(ray.cluster_resources().get("CPU", 1)), 1)
    remote = ray.remote(num_cpus=1, max_retries=RAY_MAX_RETRIES)(fn)
    queue = list(reversed(tasks))
    pending: list = []
    try:
        while queue or pending:
            while queue and len(pending) < window:
                pending.append(remote.remote(queue.pop()))
            done, pending = ray.wait(pending, num_returns=1, timeout=1.0)
            for ref in done:
                yield ray.get(ref)
    finally:
        if started:  # our own instance: shutting it down stops its workers with it
            ray.shutdown()
        else:  # a cluster that lives on: its flights of ours must not
            # (not done for our own instance: a forced cancel racing a task's reply trips a
            # check in Ray's core worker, "Tried to complete task that was not pending", and
            # the driver dies with exit 1 instead of the campaign's 130 after Ctrl-C)
            for ref in pending:
                ray.cancel(ref, force=True)


BACKENDS: dict[str, Callable[[Sequence[dict], Backend], Iterator[dict]]] = {
    "serial": serial_rows, "pool": pool_rows, "ray": ray_rows,
}


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


# --------------------------------------------------------------------------- the campaign


@dataclass
class RunReport:
    flown: int
    crashed: int
    errors: int
    interrupted: bool
    wall_s: float
    sim_s: float


def run_flights(tasks: Sequence[FlightTask], writer: Any, backend: Backend, *,
                progress: bool | None = None) -> RunReport:
    """Fly the tasks not yet in ``writer`` on ``backend``; every finished row goes to it."""
    from quadsitl.log.progress import progress_bar
    from quadsitl.runtime.clock import Stopwatch

    done = writer.done
    todo = [task_payload(t) for t in tasks if t.row not in done]
    crashed = sum(1 for r in writer.rows if r.get("status") == "crashed")
    bar = progress_bar(len(tasks), unit="flight", enabled=progress, initial=len(done), smoothing=0.1)
    bar.set_postfix(crashed=crashed)
    watch = Stopwatch()
    last_checkpoint = 0.0
    flown = errors = 0
    sim_s = 0.0
    interrupted = False
    rows = BACKENDS[backend.kind](todo, backend)
    try:
        for row in rows:
            writer.add(row)
            flown += 1
            sim_s += row.get("sim_s") or 0.0
            crashed += row.get("status") == "crashed"
            errors += row.get("status") == "error"
            bar.update(1)
            bar.set_postfix(crashed=crashed, refresh=False)
            if watch.elapsed_s() - last_checkpoint > CHECKPOINT_S:
                writer.checkpoint()
                last_checkpoint = watch.elapsed_s()
    except KeyboardInterrupt:
        interrupted = True
    finally:
        rows.close()  # cancels what is pending (and shuts a Ray it started down)
        bar.close()
        writer.checkpoint()
    return RunReport(flown=flown, crashed=crashed, errors=errors, interrupted=interrupted,
                     wall_s=watch.elapsed_s(), sim_s=sim_s)
