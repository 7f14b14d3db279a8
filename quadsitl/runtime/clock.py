"""Pacing simulated time against the wall clock — the only module that reads a real clock.

Everything else that needs wall time takes it from here: the daemon's pacing and signing
timestamps, the logging edge's calendar stamps and flush latency (``quadsitl.log``), the
durable writer's coalescing; ``tests/test_layers.py`` keeps it so.

``Pacer(speed)`` with ``speed = 1`` runs in real time, ``N`` at N× real time and ``None``
(``--speed max``) in lockstep, as fast as the CPU allows. Deadlines are absolute: the wall
time at which simulated time ``t`` is due is ``anchor_wall + (t − anchor_sim) / speed``, so
sleeping never accumulates drift. A chunk of simulated time that finishes later than its
deadline by more than the tolerance counts as a missed deadline.
"""

from __future__ import annotations

import time
from collections.abc import Callable


def unix_time_s() -> float:
    """Calendar time (MAVLink signing timestamps count from 2015-01-01 UTC)."""
    return time.time()


def cpu_time_s() -> float:
    """CPU time of this process (what planning costs, whatever else the machine runs)."""
    return time.process_time()


def thread_cpu_s() -> float:
    """CPU time of the calling thread: what the paced loop itself spends on a chunk, which a
    busy machine's other processes do not inflate (they make it late, not longer)."""
    return time.thread_time()


def unix_time_us() -> int:
    """Calendar time in integer microseconds, exact (a ``.tlog`` record's timestamp)."""
    return time.time_ns() // 1000


def monotonic_s() -> float:
    """Wall time that never steps back, for intervals (flush latency, write coalescing)."""
    return time.monotonic()


def parse_speed(text: str) -> float | None:
    """``"max"`` → None (lockstep); ``"1"``, ``"2.5"`` → a positive speed factor."""
    if text.strip().lower() == "max":
        return None
    try:
        speed = float(text)
    except ValueError:
        raise ValueError(f"speed must be a positive number or 'max', got {text!r}") from None
    if not speed > 0 or speed != speed or speed == float("inf"):
        raise ValueError(f"speed must be a positive number or 'max', got {text!r}")
    return speed


class Pacer:
    def __init__(
        self,
        speed: float | None,
        *,
        tolerance_s: float = 0.005,
        now: Callable[[], float] = monotonic_s,
    ) -> None:
        self._now = now
        self.tolerance_s = tolerance_s
        self.missed_deadlines = 0
        self.max_lateness_s = 0.0
        self.window_max_lateness_s = 0.0  # since ``take_window`` last ran (live reports)
        self._speed = speed
        self._anchor_wall = now()
        self._anchor_sim_us = 0

    @property
    def speed(self) -> float | None:
        return self._speed

    def wall_s(self) -> float:
        return self._now()

    def set_speed(self, speed: float | None, sim_t_us: int) -> None:
        """Change speed without a jump: re-anchor at the current simulated time."""
        self._speed = speed
        self.reanchor(sim_t_us)

    def reanchor(self, sim_t_us: int) -> None:
        self._anchor_wall = self._now()
        self._anchor_sim_us = sim_t_us

    def deadline_s(self, sim_t_us: int) -> float:
        if self._speed is None:
            return self._now()
        return self._anchor_wall + (sim_t_us - self._anchor_sim_us) * 1e-6 / self._speed

    def delay_s(self, sim_t_us: int) -> float:
        """Seconds to wait before simulated time may pass ``sim_t_us`` (0 if late or lockstep)."""
        if self._speed is None:
            return 0.0
        lateness = self._now() - self.deadline_s(sim_t_us)
        if lateness > self.tolerance_s:
            self.missed_deadlines += 1
            if lateness > self.max_lateness_s:
                self.max_lateness_s = lateness
            if lateness > self.window_max_lateness_s:
                self.window_max_lateness_s = lateness
        return max(0.0, -lateness)

    def take_window(self) -> float:
        """The largest lateness of a missed deadline since the last call (0: none missed)."""
        w, self.window_max_lateness_s = self.window_max_lateness_s, 0.0
        return w


class Stopwatch:
    """Wall time elapsed, for reporting real-time factors."""

    def __init__(self, now: Callable[[], float] = time.perf_counter) -> None:
        self._now = now
        self._start = now()

    def elapsed_s(self) -> float:
        return self._now() - self._start
