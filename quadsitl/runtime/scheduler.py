"""Fixed-rate tasks in integer-microsecond simulated time.

Every task has a period and an offset in µs; at each tick the scheduler runs, in the order
they were added, the tasks with ``(t_us - offset_us) % period_us == 0``. Integer time keeps
1000/500/250/50 Hz schedules exact for ever and makes lockstep runs bit-for-bit repeatable.
The base tick is the greatest common divisor of all periods and offsets.

Fast path: the schedule repeats every hyperperiod (the least common multiple of the
periods), so when that is at most ``MAX_TABLE_TICKS`` base ticks the scheduler precomputes,
for each tick of the hyperperiod, the tuple of tasks due — one index and a loop over only
the due tasks per tick, instead of a modulo test per task. A runner with its own tick loop
(``EmbeddedSim.run_until``) iterates that table directly (:meth:`Scheduler.table`), and
re-reads it when :attr:`Scheduler.version` says a task was added.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Task:
    name: str
    period_us: int
    fn: Callable[[int], None]
    offset_us: int = 0


def period_us_from_hz(rate_hz: float) -> int:
    """Period of a rate, which must divide a second into whole microseconds."""
    if not rate_hz > 0:
        raise ValueError(f"rate must be > 0 Hz, got {rate_hz}")
    period = round(1e6 / rate_hz)
    if abs(period * rate_hz - 1e6) > 1e-3:
        raise ValueError(f"{rate_hz} Hz is not a whole number of microseconds")
    return period


MAX_TABLE_TICKS = 100_000


class Scheduler:
    def __init__(self) -> None:
        self._tasks: list[Task] = []
        self._due: list[tuple[int, int, Callable[[int], None]]] = []
        self._table: tuple[tuple[Callable[[int], None], ...], ...] | None = None
        self.tick_us = 0
        self.version = 0  # bumped by every add: a cached table is stale

    @property
    def tasks(self) -> tuple[Task, ...]:
        return tuple(self._tasks)

    def add(self, name: str, period_us: int, fn: Callable[[int], None], offset_us: int = 0) -> None:
        if period_us <= 0:
            raise ValueError(f"task {name!r}: period must be > 0 µs")
        if not 0 <= offset_us < period_us:
            raise ValueError(f"task {name!r}: offset must be in [0, period)")
        self._tasks.append(Task(name, period_us, fn, offset_us))
        self._due.append((period_us, offset_us, fn))
        self.tick_us = math.gcd(self.tick_us, period_us, offset_us)
        self._table = None  # rebuilt lazily
        self.version += 1

    def table(self) -> tuple[tuple[Callable[[int], None], ...], ...]:
        """The tasks due at each base tick of the hyperperiod, in order added.

        Entry ``k`` is what :meth:`run` runs at ``t_us`` with ``(t_us // tick_us) % len == k``.
        Empty when the hyperperiod is longer than ``MAX_TABLE_TICKS`` (then only :meth:`run`).
        """
        if self._table is None:
            self._build_table()
        return self._table  # type: ignore[return-value]

    def _build_table(self) -> None:
        hyper = math.lcm(*(p for p, _, _ in self._due))
        n = hyper // self.tick_us
        if n > MAX_TABLE_TICKS:
            self._table = ()
            return
        self._table = tuple(
            tuple(fn for p, o, fn in self._due if (k * self.tick_us - o) % p == 0)
            for k in range(n)
        )

    def run(self, t_us: int) -> None:
        """Run every task due at ``t_us`` (which must be a multiple of ``tick_us``)."""
        table = self._table
        if table is None:
            self._build_table()
            table = self._table
        if table:
            for fn in table[(t_us // self.tick_us) % len(table)]:
                fn(t_us)
            return
        for period, offset, fn in self._due:
            if (t_us - offset) % period == 0:
                fn(t_us)
