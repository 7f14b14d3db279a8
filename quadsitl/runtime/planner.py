"""Mission planning in a worker process, so the paced loop never waits for it.

``PlanningDesk`` is the daemon's side: an upload to check (the mission server's ``check``
hook) and a mission start waiting for a plan (``Commander.plan_wanted``) are queued for the
worker, and each answer goes back where it was asked for (``LinkCore.mission_checked``, the
MISSION_ACK with the verdict; ``Commander.offer_plan``).

``PlannerWorker.submit(request)`` hands a ``guidance.preplan.PlanRequest`` to one worker
process; ``poll(budget_s)`` (called by the daemon between chunks of simulated time) returns
the ``Planned`` answer once it is complete. A process, not a thread: a thread planning in
this interpreter would hold the GIL for up to its 5 ms switch interval at a time, which is
the paced loop's whole lateness budget.

The plan comes back as pickled pieces, in blobs of about ``BLOB_BYTES``, and ``poll``
unpickles them a few at a time within its wall-time budget: unpickling a 1,000-piece plan in
one call holds the GIL for a third of a second. The worker is started (and its imports
warmed) with the daemon, so the first upload does not wait for an interpreter to start.
``spawn``, not ``fork``: the daemon has threads (the durable writer, rerun) by the time a
mission arrives, and forking a threaded process can copy a held lock.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import pickle
import threading
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from quadsitl.guidance.plan import MissionPlan
from quadsitl.guidance.preplan import Planned, PlanRequest, plan_answer
from quadsitl.runtime.clock import cpu_time_s

log = logging.getLogger("quadsitl.daemon")

BLOB_BYTES = 32_768


def _warm() -> None:
    """In the worker, once: let go of the daemon's stdout and stderr (a worker outliving a
    killed daemon would hold its output pipe open, and whoever reads it would wait forever),
    leave when the daemon is gone, lower its priority (on a busy machine the paced loop must
    win the CPU, not the planner) and load numpy, scipy and the planner."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    parent = os.getppid()
    threading.Thread(target=_exit_with, args=(parent,), daemon=True, name="planner-parent-watch").start()
    try:
        os.nice(10)
    except OSError:  # pragma: no cover - not permitted here: plan at the same priority
        pass
    import quadsitl.guidance.mission  # noqa: F401


def _exit_with(parent: int) -> None:
    """End this worker when its parent (the daemon) has died, even by SIGKILL."""
    while os.getppid() == parent:
        threading.Event().wait(0.5)
    os._exit(0)


def _plan(req: PlanRequest) -> tuple:
    """In the worker: (error, error_seq, cpu_s, shell, blobs) with the pieces pickled in blobs."""
    ans = plan_answer(req, cpu_time_s)
    plan = ans.plan
    if plan is None:
        return ans.error, ans.error_seq, ans.cpu_s, None, []
    blobs, group, size = [], [], 0
    for piece in plan.pieces:
        b = pickle.dumps(piece, protocol=pickle.HIGHEST_PROTOCOL)
        group.append(b)
        size += len(b)
        if size >= BLOB_BYTES:
            blobs.append(group)
            group, size = [], 0
    if group:
        blobs.append(group)
    shell = (plan.marks, plan.report, plan.end_pos_ned_m, plan.end_yaw_rad, plan.lands, plan.hold_controller)
    return None, None, ans.cpu_s, pickle.dumps(shell, protocol=pickle.HIGHEST_PROTOCOL), blobs


class PlannerWorker:
    def __init__(self) -> None:
        self._start()
        self._req: PlanRequest | None = None
        self._future: Future | None = None
        self._pieces: list = []
        self._left: list = []  # pickled pieces still to unpickle
        self._answer: tuple | None = None

    def _start(self) -> None:
        self._pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                                         initializer=_warm)
        self.warm = self._pool.submit(int)  # the process starts (and warms) now, not at the first upload

    @property
    def busy(self) -> bool:
        return self._req is not None

    @property
    def request(self) -> PlanRequest | None:
        return self._req

    def submit(self, req: PlanRequest) -> None:
        """Plan ``req`` (an earlier request's answer, if still pending, is dropped)."""
        if self._future is not None:
            self._future.cancel()
        try:
            future = self._pool.submit(_plan, req)
        except Exception as exc:  # noqa: BLE001 - a broken pool: this request fails, the next gets a new worker
            future = Future()
            future.set_exception(exc)
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._start()
        self._req, self._future, self._pieces, self._left, self._answer = req, future, [], [], None

    def poll(self, budget_s: float, wall_s: Callable[[], float]) -> Planned | None:
        """The answer when it is complete, else None; unpickles for at most ``budget_s``."""
        if self._req is None or self._future is None:
            return None
        if self._answer is None:
            if not self._future.done():
                return None
            try:
                self._answer = self._future.result()
            except Exception as exc:  # noqa: BLE001 - a dead worker refuses the mission, it does not stop the vehicle
                if isinstance(exc, BrokenProcessPool):
                    self._pool.shutdown(wait=False, cancel_futures=True)
                    self._start()  # the next request gets a new worker
                return self._finish(Planned(self._req, None, f"planner failed ({type(exc).__name__}: {exc})"))
            self._left = [b for group in self._answer[4] for b in group]
            self._left.reverse()
        error, error_seq, cpu_s, shell, _ = self._answer
        if error is not None:
            return self._finish(Planned(self._req, None, error, error_seq, cpu_s))
        stop = wall_s() + budget_s
        while self._left and wall_s() < stop:
            self._pieces.append(pickle.loads(self._left.pop()))
        if self._left:
            return None
        marks, report, end_pos, end_yaw, lands, hold_ctrl = pickle.loads(shell)
        plan = MissionPlan(self._pieces, marks, report, end_pos, end_yaw, lands, hold_ctrl)
        return self._finish(Planned(self._req, plan, cpu_s=cpu_s))

    def _finish(self, ans: Planned) -> Planned:
        self._req = self._future = self._answer = None
        self._pieces, self._left = [], []
        return ans

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


PLAN_BUDGET_S = 0.001  # wall time per chunk for taking in a worker's plan


class PlanningDesk:
    """The worker's requests and answers, between the mission server and the commander."""

    def __init__(self, commander, link, worker: PlannerWorker | None = None) -> None:
        self.worker = worker if worker is not None else PlannerWorker()
        self.commander = commander
        self.link = link
        self._check_req: PlanRequest | None = None  # the request of the upload being checked
        self._check_items = None
        self._queue: list[PlanRequest] = []  # waiting for the worker

    def check(self, items, t_us: int) -> None:
        """An upload is complete: plan it from where it would start now; the mission server
        acknowledges when the verdict comes (``service``)."""
        req = self.commander.plan_request(items=items)
        self._check_req, self._check_items = req, items
        self._queue.append(req)

    @property
    def pending(self) -> bool:
        """An upload is being checked or a mission start waits for its plan."""
        return self._check_req is not None or self.commander.plan_wanted is not None

    def service(self, t_us: int, wall_s: Callable[[], float]) -> list[bytes]:
        """Hand waiting requests to the worker; take in its answer within PLAN_BUDGET_S."""
        pl, want = self.worker, self.commander.plan_wanted
        if want is not None and want is not pl.request and want not in self._queue:
            self._queue.append(want)
        if not pl.busy and self._queue:
            req = self._queue.pop(0)
            if req is self._check_req or req is self.commander.plan_wanted:  # else superseded
                pl.submit(req)
        ans = pl.poll(PLAN_BUDGET_S, wall_s)
        if ans is None:
            return []
        log.info("planned %d items in %.3f s CPU%s", len(ans.request.items), ans.cpu_s,
                 "" if ans.plan is not None else f": {ans.error}")
        if ans.request is self.commander.plan_wanted:
            self.commander.offer_plan(ans, t_us)
        if ans.request is not self._check_req:
            return []
        items, self._check_items, self._check_req = self._check_items, None, None
        return self.link.mission_checked(items, ans.refusal, t_us, ans if ans.plan is not None else None)
